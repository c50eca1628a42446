#pragma once
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "bearnav/config.hpp"

namespace bearnav::cli {

// A small argument parser that gives every subcommand the same --help and the same one-line
// errors. Declare options, then parse(); values are read back by long name.
class Args {
 public:
  Args(std::string usage, std::string description);

  Args& positional(const std::string& name, const std::string& help, bool required = true);
  // Repeated positionals collect into a list (the last declared positional only).
  Args& positional_list(const std::string& name, const std::string& help);
  Args& option(const std::string& name, const std::string& value_name, const std::string& help,
               std::optional<std::string> default_value = std::nullopt);
  // An option that may be given several times (--dataset A --dataset B).
  Args& repeated_option(const std::string& name, const std::string& value_name,
                        const std::string& help);
  Args& flag(const std::string& name, const std::string& help);

  // Returns false when --help was printed; throws Error on a bad command line.
  bool parse(int argc, char** argv);

  bool has(const std::string& name) const;
  std::string get(const std::string& name) const;  // throws Error when absent
  std::optional<std::string> get_optional(const std::string& name) const;
  double get_number(const std::string& name) const;
  int get_int(const std::string& name) const;
  const std::vector<std::string>& list(const std::string& name) const;
  bool flag_set(const std::string& name) const;
  void print_help() const;

 private:
  struct Spec {
    std::string name, value_name, help;
    std::optional<std::string> default_value;
    bool is_flag = false;
    bool repeated = false;
  };
  struct Positional {
    std::string name, help;
    bool required = true;
    bool list = false;
  };
  const Spec* find_option(const std::string& name) const;

  std::string usage_, description_;
  std::vector<Spec> options_;
  std::vector<Positional> positionals_;
  std::map<std::string, std::vector<std::string>> values_;
  std::map<std::string, bool> flags_;
};

// The config named by --config, or the built-in default when the option is absent.
Config config_option(const Args& args);

using CommandFunction = std::function<int(int argc, char** argv)>;

struct Command {
  std::string name;
  std::string summary;
  CommandFunction run;
};

// Subcommands register themselves from their own file, so adding one touches nothing else.
std::map<std::string, Command>& command_table();
struct CommandRegistrar {
  CommandRegistrar(std::string name, std::string summary, CommandFunction run);
};

}  // namespace bearnav::cli

// argv[0] inside `run` is the subcommand's name ("align").
#define BEARNAV_COMMAND(identifier, name, summary, function) \
  static ::bearnav::cli::CommandRegistrar identifier##_registrar(name, summary, function)
