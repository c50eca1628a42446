#include "bearnav/file_io.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "bearnav/error.hpp"

namespace fs = std::filesystem;

namespace bearnav {
namespace {

[[noreturn]] void fail_io(const fs::path& file, const std::string& what, int error) {
  throw Error(file.string() + ": " + what + ": " + std::strerror(error));
}

// Reads errno before anything else can change it.
[[noreturn]] void fail_errno(const fs::path& file, const char* what) {
  const int error = errno;
  fail_io(file, what, error);
}

std::string kind_of(mode_t mode) {
  if (S_ISDIR(mode)) return "a folder";
  if (S_ISFIFO(mode)) return "a FIFO";
  if (S_ISSOCK(mode)) return "a socket";
  if (S_ISCHR(mode) || S_ISBLK(mode)) return "a device";
  return "something else";
}

[[noreturn]] void fail_not_regular(const fs::path& file, mode_t mode, const std::string& what) {
  throw Error(file.string() + ": cannot read the " + what + ": it is " + kind_of(mode) +
              ", not a regular file");
}

void sync_file(const fs::path& file) {
  const int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) fail_errno(file, "cannot open to sync");
  const int rc = ::fsync(fd);
  const int error = errno;
  ::close(fd);
  if (rc != 0) fail_io(file, "fsync failed", error);
}

// Text of a nlohmann exception without its "[json.exception.parse_error.101] " prefix.
std::string without_prefix(const std::string& what) {
  const auto end = what.find("] ");
  return what.rfind("[json.exception", 0) == 0 && end != std::string::npos ? what.substr(end + 2)
                                                                           : what;
}

}  // namespace

void require_regular_file(const fs::path& file, const std::string& what) {
  struct stat info {};
  if (::stat(file.c_str(), &info) != 0) {
    const int error = errno;
    if (error == ENOENT) throw Error(file.string() + ": cannot read the " + what + " (does it exist?)");
    fail_io(file, "cannot read the " + what, error);
  }
  if (!S_ISREG(info.st_mode)) fail_not_regular(file, info.st_mode, what);
}

std::string read_file(const fs::path& file, const std::string& what) {
  // O_NONBLOCK: a FIFO opens at once instead of waiting for a writer, and is refused below.
  const int fd = ::open(file.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    const int error = errno;
    if (error == ENOENT) throw Error(file.string() + ": cannot read the " + what + " (does it exist?)");
    fail_io(file, "cannot read the " + what, error);
  }
  struct stat info {};
  if (::fstat(fd, &info) != 0 || !S_ISREG(info.st_mode)) {
    ::close(fd);
    fail_not_regular(file, info.st_mode, what);
  }
  std::string text;
  char buffer[65536];
  for (;;) {
    const ssize_t n = ::read(fd, buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const int error = errno;
      ::close(fd);
      fail_io(file, "cannot read the " + what, error);
    }
    if (n == 0) break;
    text.append(buffer, static_cast<std::size_t>(n));
  }
  ::close(fd);
  return text;
}

nlohmann::json parse_json(const std::string& text, const std::string& origin,
                          bool allow_comments) {
  // The parser itself keeps its own stack, but everything done with the value afterwards
  // recurses, so the depth is refused while parsing.
  const nlohmann::json::parser_callback_t limit_depth =
      [&](int depth, nlohmann::json::parse_event_t event, nlohmann::json&) {
        if ((event == nlohmann::json::parse_event_t::object_start ||
             event == nlohmann::json::parse_event_t::array_start) &&
            depth >= kMaxJsonDepth)
          throw Error(origin + ": not valid JSON: nested deeper than " +
                      std::to_string(kMaxJsonDepth) + " levels");
        return true;
      };
  try {
    return nlohmann::json::parse(text, limit_depth, true, allow_comments);
  } catch (const nlohmann::json::exception& e) {
    // parse_error for syntax, out_of_range for numbers a double cannot hold.
    throw Error(origin + ": not valid JSON: " + without_prefix(e.what()));
  }
}

nlohmann::json read_json_file(const fs::path& file, const std::string& what,
                              bool allow_comments) {
  return parse_json(read_file(file, what), file.string(), allow_comments);
}

void write_file_atomically(const fs::path& file,
                           const std::function<void(const fs::path& temp)>& write_temp,
                           bool sync) {
  const fs::path temp = file.parent_path() / ("." + file.filename().string() + ".tmp-" +
                                              std::to_string(::getpid()) +
                                              file.extension().string());
  try {
    write_temp(temp);
    if (sync) sync_file(temp);
    if (::rename(temp.c_str(), file.c_str()) != 0) fail_errno(file, "cannot write");
  } catch (const Error&) {
    ::unlink(temp.c_str());
    throw;
  } catch (const std::exception& e) {
    ::unlink(temp.c_str());
    throw Error(file.string() + ": cannot write: " + e.what());
  }
  if (sync) sync_directory(file.parent_path().empty() ? fs::path(".") : file.parent_path());
}

void write_file_atomically(const fs::path& file, const std::string& bytes, bool sync) {
  write_file_atomically(
      file,
      [&](const fs::path& temp) {
        const int fd = ::open(temp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
        if (fd < 0) fail_errno(file, "cannot create");
        try {
          write_all(fd, file, bytes);
        } catch (...) {
          ::close(fd);
          throw;
        }
        if (::close(fd) != 0) fail_errno(file, "write failed");
      },
      sync);
}

void write_all(int fd, const fs::path& file, const std::string& bytes) {
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) fail_errno(file, "write failed");
    done += static_cast<std::size_t>(n);
  }
}

void sync_directory(const fs::path& directory) {
  const int fd = ::open(directory.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) fail_errno(directory, "cannot open to sync");
  const int rc = ::fsync(fd);
  const int error = errno;
  ::close(fd);
  if (rc != 0) fail_io(directory, "fsync failed", error);
}

}  // namespace bearnav
