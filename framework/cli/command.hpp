#pragma once
#include <functional>
#include <map>
#include <string>

#include "bearnav/cli_args.hpp"

namespace bearnav::cli {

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
