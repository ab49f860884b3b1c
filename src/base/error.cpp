// Out-of-line destructors anchor the exception vtables in libcrbm, so `catch` works across the
// core, the plugins and the application.
#include "crbm/error.hpp"

#include <utility>

namespace crbm {

Error::~Error() = default;
InvalidArgument::~InvalidArgument() = default;
BackendLoadError::~BackendLoadError() = default;
TrainingDiverged::~TrainingDiverged() = default;

UnknownHyperparameter::UnknownHyperparameter(const std::string& message, std::string name,
                                             std::vector<std::string> known)
    : InvalidArgument(message), name_(std::move(name)), known_(std::move(known)) {}
UnknownHyperparameter::~UnknownHyperparameter() = default;

DeviceError::DeviceError(const std::string& message, int code, std::string call, std::string where)
    : Error(message), code_(code), call_(std::move(call)), where_(std::move(where)) {}
DeviceError::~DeviceError() = default;

BuildError::BuildError(const std::string& message, std::string log)
    : Error(message), log_(std::move(log)) {}
BuildError::~BuildError() = default;

FormatError::FormatError(const std::string& message, std::string file, long line)
    : Error(file.empty() ? message
                         : (line > 0 ? file + ":" + std::to_string(line) + ": " + message
                                     : file + ": " + message)),
      file_(std::move(file)),
      line_(line) {}
FormatError::~FormatError() = default;

}  // namespace crbm
