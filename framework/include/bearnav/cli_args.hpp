#pragma once
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "bearnav/config.hpp"
#include "bearnav/export.hpp"

namespace bearnav::cli {

// A small argument parser that gives every subcommand, built in or a separate bearnav-NAME
// executable, the same --help and the same one-line errors. Declare options, then parse();
// values are read back by long name.
class BEARNAV_API Args {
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

  // Returns false when --help was printed; throws Error on a bad command line. Messages do not
  // name the command: the caller prefixes "bearnav NAME: ".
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
BEARNAV_API Config config_option(const Args& args);

// Runs a subcommand's body with the exit codes its users script against: the body's own code; 2
// and one line "COMMAND: error: ..." for an Error (a bad argument, config or dataset); 3 and
// "COMMAND: internal error: ..." for any other exception.
BEARNAV_API int run_command(const std::string& command, const std::function<int()>& body);

}  // namespace bearnav::cli
