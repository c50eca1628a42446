#include "command.hpp"

namespace bearnav::cli {

std::map<std::string, Command>& command_table() {
  static std::map<std::string, Command> table;
  return table;
}

CommandRegistrar::CommandRegistrar(std::string name, std::string summary, CommandFunction run) {
  command_table()[name] = Command{name, std::move(summary), std::move(run)};
}

}  // namespace bearnav::cli
