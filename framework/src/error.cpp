#include "bearnav/error.hpp"

namespace bearnav {

Error::~Error() = default;

ParamError::ParamError(std::string pointer, std::string problem)
    : Error(pointer + ": " + problem), pointer_(std::move(pointer)), problem_(std::move(problem)) {}

ParamError::~ParamError() = default;

}  // namespace bearnav
