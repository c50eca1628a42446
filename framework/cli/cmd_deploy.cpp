// bearnav deploy: a self-contained folder for one robot, made from the running bearnav and the
// plugins its config names, and a check that such a folder is still what was deployed.
#include <elf.h>
#include <link.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <iostream>
#include <map>
#include <set>
#include <sstream>

#include "bearnav/pipeline.hpp"
#include "command.hpp"
#include "sha256.hpp"

namespace fs = std::filesystem;

namespace bearnav::cli {
namespace {

constexpr const char* kBundleManifest = "bearnav-bundle.json";
constexpr const char* kPackageList = "debian-packages.txt";
constexpr int kBundleFormat = 1;

std::string shell_quoted(const std::string& text) {
  std::string quoted = "'";
  for (char c : text) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

// Runs a command line and returns what it printed on stdout; stderr is discarded.
std::string output_of(const std::string& command) {
  FILE* pipe = ::popen((command + " 2>/dev/null").c_str(), "r");
  if (!pipe) throw Error("cannot run " + command);
  std::string text;
  char buffer[4096];
  size_t n = 0;
  while ((n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0) text.append(buffer, n);
  ::pclose(pipe);
  return text;
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

// The libraries of this bearnav that this process has loaded (libbearnav and its siblings): those
// named libbearnav* in the framework library's folder, which may be a system folder shared with
// the libraries Debian provides.
std::vector<fs::path> framework_libraries(const fs::path& lib_dir) {
  struct Search {
    fs::path dir;
    std::vector<fs::path> found;
  } search{fs::canonical(lib_dir), {}};
  ::dl_iterate_phdr(
      [](dl_phdr_info* info, size_t, void* data) {
        auto* s = static_cast<Search*>(data);
        if (!info->dlpi_name || !*info->dlpi_name) return 0;
        const fs::path file = info->dlpi_name;
        std::error_code error;
        if (file.filename().string().rfind("libbearnav", 0) == 0 &&
            fs::canonical(file.parent_path(), error) == s->dir)
          s->found.push_back(file);
        return 0;
      },
      &search);
  return search.found;
}

struct DebianPackage {
  std::string name;
  std::string version;
};

// The libraries an ELF file names in its dynamic section (DT_NEEDED), as the dynamic loader reads
// them: only the direct ones, since the Debian packages providing them bring their own.
std::vector<std::string> needed_libraries(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::vector<char> data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auto header = [&](size_t offset, size_t size) {
    if (offset + size > data.size()) throw Error(file.string() + ": not a complete ELF file");
    return data.data() + offset;
  };
  Elf64_Ehdr elf;
  std::memcpy(&elf, header(0, sizeof elf), sizeof elf);
  if (std::memcmp(elf.e_ident, ELFMAG, SELFMAG) != 0 || elf.e_ident[EI_CLASS] != ELFCLASS64)
    throw Error(file.string() + ": not a 64-bit ELF file");
  std::vector<Elf64_Shdr> sections(elf.e_shnum);
  for (size_t i = 0; i < sections.size(); ++i)
    std::memcpy(&sections[i], header(elf.e_shoff + i * elf.e_shentsize, sizeof(Elf64_Shdr)),
                sizeof(Elf64_Shdr));
  std::vector<std::string> needed;
  for (const Elf64_Shdr& section : sections) {
    if (section.sh_type != SHT_DYNAMIC || section.sh_link >= sections.size()) continue;
    const Elf64_Shdr& strings = sections[section.sh_link];
    for (size_t at = 0; at + sizeof(Elf64_Dyn) <= section.sh_size; at += sizeof(Elf64_Dyn)) {
      Elf64_Dyn entry;
      std::memcpy(&entry, header(section.sh_offset + at, sizeof entry), sizeof entry);
      if (entry.d_tag == DT_NULL) break;
      if (entry.d_tag != DT_NEEDED || entry.d_un.d_val >= strings.sh_size) continue;
      const char* name = header(strings.sh_offset + entry.d_un.d_val, 1);
      needed.emplace_back(name, strnlen(name, strings.sh_size - entry.d_un.d_val));
    }
  }
  return needed;
}

// The Debian package that installed `library` (a path as the loader resolved it), or "".
std::string debian_package_of(const fs::path& library) {
  // dpkg records a file under the path its package shipped it at, which on a merged-/usr system
  // may be the /lib or the /usr/lib spelling of the same file.
  const std::string path = library.string();
  const std::string other = path.rfind("/usr/", 0) == 0 ? path.substr(4) : "/usr" + path;
  for (const auto& line : lines_of(output_of("dpkg-query -S " + shell_quoted(path) + " " +
                                             shell_quoted(other)))) {
    const auto colon = line.find(": /");
    if (colon != std::string::npos && line.rfind("diversion", 0) != 0)
      return line.substr(0, line.find_first_of(",:"));
  }
  return "";
}

// The Debian packages that provide the shared libraries `elf_files` link directly and the bundle
// does not hold (the packages bring their own dependencies), as dpkg knows them on this machine.
// Throws Error when a library is not found here or belongs to no package.
std::vector<DebianPackage> debian_packages_needed(const std::vector<fs::path>& elf_files) {
  std::set<std::string> shipped;
  for (const auto& file : elf_files) shipped.insert(file.filename().string());
  std::set<std::string> names;
  for (const auto& file : elf_files) {
    std::map<std::string, fs::path> resolved;  // libopencv_core.so.406 -> /usr/lib/...
    for (const auto& line : lines_of(output_of("ldd " + shell_quoted(file.string())))) {
      const auto start = line.find_first_not_of(" \t");
      const auto arrow = line.find(" => ");
      if (start == std::string::npos || arrow == std::string::npos) continue;
      const std::string library = line.substr(start, arrow - start);
      if (line.compare(arrow + 4, 9, "not found") == 0)
        throw Error(file.string() + " needs " + library + ", which this machine lacks");
      resolved[library] = line.substr(arrow + 4, line.rfind(" (") - arrow - 4);
    }
    for (const auto& library : needed_libraries(file)) {
      if (shipped.count(library)) continue;
      const std::string package = resolved.count(library) ? debian_package_of(resolved[library]) : "";
      if (package.empty())
        throw Error(file.string() + " needs " + library +
                    ", which no Debian package on this machine provides (dpkg-query -S)");
      names.insert(package);
    }
  }
  if (names.empty()) return {};
  std::string versions = "dpkg-query -W -f='${Package} ${Version}\\n'";
  for (const auto& name : names) versions += " " + shell_quoted(name);
  std::vector<DebianPackage> packages;
  for (const auto& line : lines_of(output_of(versions))) {
    const auto space = line.find(' ');
    if (space != std::string::npos) packages.push_back({line.substr(0, space), line.substr(space + 1)});
  }
  return packages;
}

std::string utc_now() {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  return text;
}

void copy_into(const fs::path& from, const fs::path& to) {
  std::error_code error;
  fs::copy_file(from, to, fs::copy_options::overwrite_existing, error);
  if (error) throw Error(to.string() + ": cannot copy " + from.string() + " there: " + error.message());
}

void write_text(const fs::path& file, const std::string& text) {
  std::ofstream out(file);
  out << text;
  if (!out.flush()) throw Error(file.string() + ": cannot write");
}

// The config as the bundle carries it: the user's own text, or, when it names plugin folders of
// this machine, the same JSON without them (the bundle carries its plugins).
std::string bundled_config_text(const fs::path& file, const Config& config) {
  std::ifstream in(file);
  std::stringstream text;
  text << in.rdbuf();
  if (config.plugin_paths().empty()) return text.str();
  nlohmann::json user = nlohmann::json::parse(text.str(), nullptr, true, /*ignore_comments=*/true);
  user.erase("plugin_paths");
  std::cout << "config: its plugin_paths are left out of the bundled copy, which is rewritten "
               "without comments\n";
  return user.dump(2) + "\n";
}

int deploy(const Args& args) {
  const fs::path config_file = args.get("config");
  const fs::path out = args.get("out");
  const Config config = Config::load(config_file);
  const PluginRegistry registry = make_registry(config);

  // Every plugin the config names, checked as a run would check it, but none is opened.
  std::vector<const PluginInfo*> plugins;
  for (const PluginSpec& spec : config.plugins()) {
    const PluginInfo* info = nullptr;
    try {
      info = &registry.find(spec.name);
      merge_checked(info->default_params, spec.params, "");
    } catch (const ParamError& e) {
      throw Error(config.origin() + ": " + spec.pointer + "/params" + e.pointer() + ": " + e.problem());
    } catch (const Error& e) {
      throw Error(config.origin() + ": " + spec.pointer + "/name: " + e.what());
    }
    if (std::find(plugins.begin(), plugins.end(), info) == plugins.end()) plugins.push_back(info);
  }

  std::error_code error;
  if (fs::exists(out, error) && !fs::is_empty(out, error))
    throw Error("--out " + out.string() + ": exists and is not empty; name a new folder");
  const fs::path plugin_dir = out / "lib" / "bearnav" / "plugins";
  for (const auto& dir : {out / "bin", plugin_dir, out / "config"}) {
    fs::create_directories(dir, error);
    if (error) throw Error(dir.string() + ": cannot create: " + error.message());
  }

  std::vector<fs::path> elf_files;
  const fs::path self = fs::read_symlink("/proc/self/exe");
  copy_into(self, out / "bin" / "bearnav");
  elf_files.push_back(out / "bin" / "bearnav");
  const fs::path lib_dir = PluginRegistry::default_search_path().front().parent_path().parent_path();
  for (const auto& library : framework_libraries(lib_dir)) {
    copy_into(library, out / "lib" / library.filename());
    elf_files.push_back(out / "lib" / library.filename());
  }

  nlohmann::json plugin_list = nlohmann::json::array();
  for (const PluginInfo* plugin : plugins) {
    if (!plugin->shadowed.empty())
      std::cerr << "bearnav deploy: warning: plugin '" << plugin->name << "' is found more than "
                << "once; bundling " << plugin->file.string() << "\n";
    const fs::path library = plugin_dir / plugin->file.filename();
    copy_into(plugin->file, library);
    elf_files.push_back(library);
    if (plugin->manifest.empty())
      write_text(plugin_manifest_path(library), probe_plugin_manifest(plugin->file).dump(2) + "\n");
    else
      copy_into(plugin->manifest, plugin_manifest_path(library));
    plugin_list.push_back({{"name", plugin->name},
                           {"kind", to_string(plugin->kind)},
                           {"version", plugin->version},
                           {"abi_version", plugin->abi_version},
                           {"opencv_version", plugin->opencv_version},
                           {"json_version", plugin->json_version},
                           {"file", fs::relative(library, out).string()}});
  }

  const fs::path bundled_config = out / "config" / config_file.filename();
  write_text(bundled_config, bundled_config_text(config_file, config));

  const std::vector<DebianPackage> packages = debian_packages_needed(elf_files);
  nlohmann::json package_list = nlohmann::json::array();
  std::string package_text;
  for (const auto& package : packages) {
    package_list.push_back({{"name", package.name}, {"version", package.version}});
    package_text += package.name + "\n";
  }
  write_text(out / kPackageList, package_text);

  nlohmann::json files = nlohmann::json::object();
  for (const auto& entry : fs::recursive_directory_iterator(out))
    if (entry.is_regular_file())
      files[fs::relative(entry.path(), out).string()] = sha256_of_file(entry.path());
  const nlohmann::json manifest = {{"bundle_format", kBundleFormat},
                                   {"bearnav_version", BEARNAV_CLI_VERSION},
                                   {"plugin_abi", kPluginAbiVersion},
                                   {"created", utc_now()},
                                   {"config", fs::relative(bundled_config, out).string()},
                                   {"plugins", plugin_list},
                                   {"debian_packages", package_list},
                                   {"files", files}};
  write_text(out / kBundleManifest, manifest.dump(2) + "\n");

  std::cout << "bundle:    " << out.string() << " (bearnav " << BEARNAV_CLI_VERSION << ")\n"
            << "plugins:  ";
  for (const PluginInfo* plugin : plugins)
    std::cout << " " << plugin->name << " (" << to_string(plugin->kind) << " " << plugin->version << ")";
  std::cout << "\nfiles:     " << files.size() << ", SHA-256 in " << kBundleManifest << "\n"
            << "needs:     " << packages.size() << " Debian packages, listed in " << kPackageList
            << " (apt-get install $(cat " << kPackageList << "))\n"
            << "run:       " << (out / "bin" / "bearnav").string() << " repeat --config "
            << bundled_config.string() << " --map MAP\n"
            << "verify:    bearnav deploy --check " << out.string() << "\n";
  return 0;
}

// Lists every file that differs from the bundle's manifest and every Debian package it needs that
// this machine lacks; 0 when there is none.
int check(const fs::path& dir) {
  const fs::path manifest_file = dir / kBundleManifest;
  std::ifstream in(manifest_file);
  if (!in) throw Error(dir.string() + ": not a bearnav bundle (no " + kBundleManifest + ")");
  const nlohmann::json manifest = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
  if (!manifest.is_object() || !manifest.contains("files") || !manifest["files"].is_object())
    throw Error(manifest_file.string() + ": not a valid bundle manifest");

  std::vector<std::string> problems;
  const nlohmann::json& files = manifest["files"];
  for (const auto& [name, sum] : files.items()) {
    const fs::path file = dir / name;
    if (!fs::is_regular_file(fs::symlink_status(file)))
      problems.push_back("missing:   " + name);
    else if (sha256_of_file(file) != sum.get<std::string>())
      problems.push_back("changed:   " + name);
  }
  std::error_code error;
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    if (entry.is_directory(error)) continue;
    const std::string name = fs::relative(entry.path(), dir).string();
    if (name != kBundleManifest && !files.contains(name)) problems.push_back("unexpected: " + name);
  }
  size_t packages = 0;
  if (manifest.contains("debian_packages")) {
    std::string query = "dpkg-query -W -f='${Package} ${db:Status-Abbrev}\\n'";
    for (const auto& package : manifest["debian_packages"]) {
      query += " " + shell_quoted(package["name"].get<std::string>());
      ++packages;
    }
    std::set<std::string> installed;
    for (const auto& line : lines_of(output_of(query)))
      if (line.find(" ii") != std::string::npos) installed.insert(line.substr(0, line.find(' ')));
    for (const auto& package : manifest["debian_packages"])
      if (!installed.count(package["name"].get<std::string>()))
        problems.push_back("not installed here: Debian package " + package["name"].get<std::string>() +
                           " " + package["version"].get<std::string>());
  }
  std::sort(problems.begin(), problems.end());
  for (const auto& problem : problems) std::cout << problem << "\n";
  if (!problems.empty()) {
    std::cout << dir.string() << ": " << problems.size()
              << (problems.size() == 1 ? " problem" : " problems") << "\n";
    return 1;
  }
  std::cout << dir.string() << ": intact: " << files.size()
            << " files match their SHA-256 checksums; the " << packages
            << " Debian packages it needs are installed\n";
  return 0;
}

int deploy_command(int argc, char** argv) {
  Args args("bearnav deploy --config ROBOT.json --out DIR | bearnav deploy --check DIR",
            "Writes a relocatable folder for one robot: this bearnav (bin/, lib/), exactly the "
            "plugins the config names, the config, the Debian packages it needs and a manifest "
            "with versions and SHA-256 checksums. --check verifies such a folder and names every "
            "file that changed.");
  args.option("config", "ROBOT.json", "the robot's config")
      .option("out", "DIR", "the folder to create (new or empty)")
      .option("check", "DIR", "verify a deployed folder instead");
  if (!args.parse(argc, argv)) return 0;
  if (args.has("check")) {
    if (args.has("config") || args.has("out")) throw Error("--check takes no --config or --out");
    return check(args.get("check"));
  }
  if (!args.has("config") || !args.has("out"))
    throw Error("expected --config ROBOT.json --out DIR, or --check DIR");
  return deploy(args);
}

}  // namespace

BEARNAV_COMMAND(deploy, "deploy", "write a robot's relocatable bundle, or check one", deploy_command);

}  // namespace bearnav::cli
