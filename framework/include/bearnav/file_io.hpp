#pragma once
// Reading user files and writing results so that bad input is a one-line Error naming the file and
// a failed write leaves nothing behind.
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>

#include "bearnav/export.hpp"

namespace bearnav {

// Deeper JSON than this is refused while parsing: configs and manifests nest a few levels, and
// copying, merging or printing a value recurses once per level.
inline constexpr int kMaxJsonDepth = 64;

// Throws Error "FILE: ..." unless `file` is a regular file (or a link to one). `what` names what
// was expected ("config file", "plugin"). Opening a FIFO would block and a folder reads as empty,
// so callers check before they open.
BEARNAV_API void require_regular_file(const std::filesystem::path& file, const std::string& what);

// The whole content of a regular file; Error naming the file when it is missing, not a regular
// file or unreadable.
BEARNAV_API std::string read_file(const std::filesystem::path& file, const std::string& what);

// Parses JSON (optionally with // and /* */ comments; a UTF-8 byte order mark is skipped). Syntax
// errors, numbers out of the range of a double (1e400) and nesting deeper than kMaxJsonDepth are an
// Error "origin: not valid JSON: ...".
BEARNAV_API nlohmann::json parse_json(const std::string& text, const std::string& origin,
                                      bool allow_comments);
BEARNAV_API nlohmann::json read_json_file(const std::filesystem::path& file,
                                          const std::string& what, bool allow_comments);

// Writes `file` through a temporary file beside it and a rename, so a reader sees the old file or
// the whole new one. `write_temp` writes the temporary file (whose name keeps the extension, for
// writers that choose the format by it). On any failure the temporary file is removed and an Error
// naming `file` is thrown. With `sync`, the data and the folder entry are fsync'ed.
BEARNAV_API void write_file_atomically(
    const std::filesystem::path& file,
    const std::function<void(const std::filesystem::path& temp)>& write_temp, bool sync = false);
BEARNAV_API void write_file_atomically(const std::filesystem::path& file, const std::string& bytes,
                                       bool sync = false);

// Writes all of `bytes` to `fd`, retrying short writes; Error naming `file` on failure.
BEARNAV_API void write_all(int fd, const std::filesystem::path& file, const std::string& bytes);

// fsync of a folder, so that files created or renamed in it survive a power cut.
BEARNAV_API void sync_directory(const std::filesystem::path& directory);

}  // namespace bearnav
