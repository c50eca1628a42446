#pragma once
#include <stdexcept>
#include <string>

#include "bearnav/export.hpp"

namespace bearnav {

// Every error a user can cause is one of these; its message is one line that names the file,
// the field and what was expected, so the CLI prints it as is and exits non-zero.
class BEARNAV_API Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
  ~Error() override;
};

// A parameter that a plugin rejected. `pointer` is relative to the plugin's parameter object
// ("/bin_width"); whoever knows the file and the enclosing pointer turns it into an Error.
class BEARNAV_API ParamError : public Error {
 public:
  ParamError(std::string pointer, std::string problem);
  ~ParamError() override;
  const std::string& pointer() const { return pointer_; }
  const std::string& problem() const { return problem_; }

 private:
  std::string pointer_;
  std::string problem_;
};

}  // namespace bearnav
