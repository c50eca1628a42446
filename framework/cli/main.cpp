// bearnav: the command-line front door. Subcommands compiled into the framework register
// themselves (command.hpp); any other `bearnav NAME` runs the executable `bearnav-NAME` found
// beside this one or on PATH, git-style, so other folders add commands without linking in here.
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <opencv2/core.hpp>
#include <set>
#include <sstream>
#include <vector>

#include "bearnav/config.hpp"
#include "bearnav/error.hpp"
#include "command.hpp"

namespace fs = std::filesystem;
using bearnav::cli::command_table;

namespace {

constexpr const char* kExternalPrefix = "bearnav-";

std::vector<fs::path> external_command_dirs() {
  std::vector<fs::path> dirs;
  std::error_code error;
  const fs::path self = fs::read_symlink("/proc/self/exe", error);
  if (!error) dirs.push_back(self.parent_path());
  std::stringstream path(std::getenv("PATH") ? std::getenv("PATH") : "");
  std::string entry;
  while (std::getline(path, entry, ':'))
    if (!entry.empty()) dirs.emplace_back(entry);
  return dirs;
}

fs::path find_external_command(const std::string& name) {
  for (const auto& dir : external_command_dirs()) {
    const fs::path candidate = dir / (kExternalPrefix + name);
    if (::access(candidate.c_str(), X_OK) == 0) return candidate;
  }
  return {};
}

std::set<std::string> external_command_names() {
  std::set<std::string> names;
  for (const auto& dir : external_command_dirs()) {
    std::error_code error;
    for (const auto& item : fs::directory_iterator(dir, error)) {
      const std::string file = item.path().filename().string();
      if (file.rfind(kExternalPrefix, 0) == 0 && ::access(item.path().c_str(), X_OK) == 0)
        names.insert(file.substr(std::string(kExternalPrefix).size()));
    }
  }
  return names;
}

std::string padded(const std::string& name) {
  constexpr size_t kColumn = 16;
  return "  " + name + std::string(name.size() < kColumn ? kColumn - name.size() : 1, ' ');
}

void print_usage() {
  std::cout << "usage: bearnav <command> [arguments] [--help]\n\n"
               "bearnav: visual teach and repeat navigation (BearNav, Krajnik et al.)\n\ncommands:\n";
  for (const auto& [name, command] : command_table())
    std::cout << padded(name) << command.summary << "\n";
  for (const auto& name : external_command_names())
    if (!command_table().count(name))
      std::cout << padded(name) << "(runs " << kExternalPrefix << name << ")\n";
  std::cout << "\n'bearnav <command> --help' describes a command.\n";
}

int run_external(const std::string& name, int argc, char** argv) {
  const fs::path program = find_external_command(name);
  if (program.empty()) {
    std::vector<std::string> known;
    for (const auto& [n, c] : command_table()) known.push_back(n);
    for (const auto& n : external_command_names()) known.push_back(n);
    std::string message = "bearnav: '" + name + "' is not a bearnav command";
    const std::string suggestion = bearnav::nearest(name, known);
    if (!suggestion.empty()) message += " (did you mean '" + suggestion + "'?)";
    std::cerr << message << "; see 'bearnav --help'\n";
    return 2;
  }
  std::vector<char*> args;
  std::string program_text = program.string();
  args.push_back(program_text.data());
  for (int i = 2; i < argc; ++i) args.push_back(argv[i]);
  args.push_back(nullptr);
  ::execv(program.c_str(), args.data());
  std::cerr << "bearnav: cannot run " << program << "\n";
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h") {
    print_usage();
    return argc < 2 ? 2 : 0;
  }
  const std::string name = argv[1];
  if (name == "--version") {
    std::cout << "bearnav " << BEARNAV_CLI_VERSION << "\n";
    return 0;
  }
  auto it = command_table().find(name);
  if (it == command_table().end()) return run_external(name, argc, argv);
  try {
    return it->second.run(argc - 1, argv + 1);
  } catch (const bearnav::Error& e) {
    std::cerr << "bearnav " << name << ": " << e.what() << "\n";
    return 2;
  } catch (const cv::Exception& e) {
    std::cerr << "bearnav " << name << ": OpenCV error: " << e.msg << "\n";
    return 3;
  } catch (const std::exception& e) {
    std::cerr << "bearnav " << name << ": " << e.what() << "\n";
    return 3;
  } catch (...) {
    // Caught so that the stack unwinds (an uncaught exception may skip the destructors that stop
    // the robot), and a plugin may throw anything: the user still gets one line.
    std::cerr << "bearnav " << name << ": an exception that is not a std::exception\n";
    return 3;
  }
}
