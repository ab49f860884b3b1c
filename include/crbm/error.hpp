// The one exception hierarchy of crbm. Nothing a user can trigger aborts the process: every
// failure is one of these, with a message that says what was wrong and what would be right.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include "crbm/export.hpp"

namespace crbm {

/// Base of every exception thrown by crbm.
class CRBM_API Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
  ~Error() override;
};

/// A caller passed something invalid: bad shapes, a tensor of another backend, a bad option.
class CRBM_API InvalidArgument : public Error {
 public:
  using Error::Error;
  ~InvalidArgument() override;
};

/// A hyperparameter the model type does not have: `name()` is the one given, `known()` the
/// type's, so that a front end can add its own names to the choices (the C API's crbm_train and
/// Python's crbm.train add their training settings).
class CRBM_API UnknownHyperparameter : public InvalidArgument {
 public:
  UnknownHyperparameter(const std::string& message, std::string name,
                        std::vector<std::string> known);
  ~UnknownHyperparameter() override;
  const std::string& name() const { return name_; }
  const std::vector<std::string>& known() const { return known_; }

 private:
  std::string name_;
  std::vector<std::string> known_;
};

/// A device call failed. `code` is the backend's status (an OpenCL error code), `call` the API
/// function, `where` the source location in crbm that made the call.
class CRBM_API DeviceError : public Error {
 public:
  DeviceError(const std::string& message, int code, std::string call, std::string where);
  ~DeviceError() override;
  int code() const { return code_; }
  const std::string& call() const { return call_; }
  const std::string& where() const { return where_; }

 private:
  int code_;
  std::string call_;
  std::string where_;
};

/// A device program failed to compile; `log()` is the compiler's build log.
class CRBM_API BuildError : public Error {
 public:
  BuildError(const std::string& message, std::string log);
  ~BuildError() override;
  const std::string& log() const { return log_; }

 private:
  std::string log_;
};

/// A backend could not be created: unknown name, plugin missing or incompatible, no device.
class CRBM_API BackendLoadError : public Error {
 public:
  using Error::Error;
  ~BackendLoadError() override;
};

/// Training produced NaN or Inf (reconstruction error or parameters), e.g. from a learning rate
/// far too high. The model is no longer usable; checkpoints written before stay good.
class CRBM_API TrainingDiverged : public Error {
 public:
  using Error::Error;
  ~TrainingDiverged() override;
};

/// A file is damaged or not of the expected format. `file` and `line` locate the problem
/// (line 0 where a line makes no sense, e.g. a binary file).
class CRBM_API FormatError : public Error {
 public:
  FormatError(const std::string& message, std::string file, long line);
  ~FormatError() override;
  const std::string& file() const { return file_; }
  long line() const { return line_; }

 private:
  std::string file_;
  long line_;
};

}  // namespace crbm
