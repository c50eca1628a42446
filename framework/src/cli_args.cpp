#include "bearnav/cli_args.hpp"

#include <algorithm>
#include <iostream>
#include <sstream>

#include "bearnav/error.hpp"

namespace bearnav::cli {

Args::Args(std::string usage, std::string description)
    : usage_(std::move(usage)), description_(std::move(description)) {
  flag("help", "show this help and exit");
}

Args& Args::positional(const std::string& name, const std::string& help, bool required) {
  positionals_.push_back({name, help, required, false});
  return *this;
}

Args& Args::positional_list(const std::string& name, const std::string& help) {
  positionals_.push_back({name, help, false, true});
  return *this;
}

Args& Args::option(const std::string& name, const std::string& value_name, const std::string& help,
                   std::optional<std::string> default_value) {
  options_.push_back({name, value_name, help, std::move(default_value), false, false});
  return *this;
}

Args& Args::repeated_option(const std::string& name, const std::string& value_name,
                            const std::string& help) {
  options_.push_back({name, value_name, help, std::nullopt, false, true});
  return *this;
}

Args& Args::flag(const std::string& name, const std::string& help) {
  options_.push_back({name, "", help, std::nullopt, true, false});
  return *this;
}

const Args::Spec* Args::find_option(const std::string& name) const {
  for (const auto& spec : options_)
    if (spec.name == name) return &spec;
  return nullptr;
}

bool Args::parse(int argc, char** argv) {
  size_t next_positional = 0;
  for (int i = 1; i < argc; ++i) {
    std::string word = argv[i];
    if (word.rfind("--", 0) == 0 && word.size() > 2) {
      std::string name = word.substr(2);
      std::optional<std::string> inline_value;
      if (const auto eq = name.find('='); eq != std::string::npos) {
        inline_value = name.substr(eq + 1);
        name = name.substr(0, eq);
      }
      const Spec* spec = find_option(name);
      if (!spec) throw Error("unknown option --" + name + " (see --help)");
      if (spec->is_flag) {
        if (inline_value) throw Error("--" + name + " takes no value");
        flags_[name] = true;
        if (name == "help") {
          print_help();
          return false;
        }
        continue;
      }
      if (!inline_value) {
        if (i + 1 >= argc) throw Error("--" + name + " needs a " + spec->value_name);
        inline_value = argv[++i];
      }
      auto& slot = values_[name];
      if (!spec->repeated) slot.clear();
      slot.push_back(*inline_value);
      continue;
    }
    if (next_positional >= positionals_.size())
      throw Error("unexpected argument '" + word + "' (see --help)");
    values_[positionals_[next_positional].name].push_back(word);
    if (!positionals_[next_positional].list) ++next_positional;
  }
  for (const auto& p : positionals_)
    if (p.required && !values_.count(p.name))
      throw Error("missing " + p.name + " (see --help)");
  for (const auto& spec : options_)
    if (spec.default_value && !values_.count(spec.name)) values_[spec.name] = {*spec.default_value};
  return true;
}

bool Args::has(const std::string& name) const { return values_.count(name) > 0; }

std::string Args::get(const std::string& name) const {
  auto it = values_.find(name);
  if (it == values_.end() || it->second.empty()) throw Error("missing --" + name);
  return it->second.back();
}

std::optional<std::string> Args::get_optional(const std::string& name) const {
  if (!has(name)) return std::nullopt;
  return get(name);
}

namespace {

// Whole-word numeric parsing: "12abc" is an error, not 12.
template <class Number, class Parse>
Number parse_whole(const std::string& option, const std::string& text, const char* expected,
                   Parse parse) {
  try {
    size_t used = 0;
    const Number value = parse(text, &used);
    if (used == text.size()) return value;
  } catch (const std::exception&) {
  }
  throw Error("--" + option + ": expected " + expected + ", got '" + text + "'");
}

}  // namespace

double Args::get_number(const std::string& name) const {
  return parse_whole<double>(name, get(name), "a number",
                             [](const std::string& t, size_t* used) { return std::stod(t, used); });
}

int Args::get_int(const std::string& name) const {
  return parse_whole<int>(name, get(name), "an integer",
                          [](const std::string& t, size_t* used) { return std::stoi(t, used); });
}

Config config_option(const Args& args) {
  return args.has("config") ? Config::load(args.get("config")) : Config::builtin_default();
}

const std::vector<std::string>& Args::list(const std::string& name) const {
  static const std::vector<std::string> empty;
  auto it = values_.find(name);
  return it == values_.end() ? empty : it->second;
}

bool Args::flag_set(const std::string& name) const {
  auto it = flags_.find(name);
  return it != flags_.end() && it->second;
}

void Args::print_help() const {
  std::cout << "usage: " << usage_ << "\n\n";
  // wrap the description at word boundaries for an 80-column terminal
  size_t column = 0;
  std::istringstream words(description_);
  for (std::string word; words >> word;) {
    if (column > 0 && column + 1 + word.size() > 79) {
      std::cout << "\n";
      column = 0;
    } else if (column > 0) {
      std::cout << ' ';
      ++column;
    }
    std::cout << word;
    column += word.size();
  }
  std::cout << "\n";
  if (!positionals_.empty()) std::cout << "\narguments:\n";
  for (const auto& p : positionals_)
    std::cout << "  " << p.name << std::string(std::max<int>(2, 24 - static_cast<int>(p.name.size())), ' ')
              << p.help << "\n";
  std::cout << "\noptions:\n";
  for (const auto& spec : options_) {
    std::string left = "--" + spec.name + (spec.is_flag ? "" : " " + spec.value_name);
    std::cout << "  " << left << std::string(std::max<int>(2, 24 - static_cast<int>(left.size())), ' ')
              << spec.help;
    if (spec.default_value) std::cout << " (default: " << *spec.default_value << ")";
    if (spec.repeated) std::cout << " (may be repeated)";
    std::cout << "\n";
  }
}

int run_command(const std::string& command, const std::function<int()>& body) {
  try {
    return body();
  } catch (const Error& e) {
    std::cerr << command << ": error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << command << ": internal error: " << e.what() << "\n";
    return 3;
  }
}

}  // namespace bearnav::cli
