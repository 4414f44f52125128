// cellmate/core/result.hpp — a value or an error with a message (std::expected is C++23; we are C++20).
//
// Used at boundaries where input can be wrong (model building, file loading, CLI parsing).
// Real-time code returns plain result codes instead (see the Ruckig-style `step()` contracts).
#pragma once

#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <variant>

namespace cellmate {

/// Broad class of an error; the message says the specifics.
enum class ErrorCode {
  kInvalidArgument,  ///< a value the caller passed is out of range, NaN, of the wrong size, ...
  kInvalidModel,     ///< a model (robot, scenario, ...) is inconsistent
  kNotFound,         ///< a named thing (robot, link, file) does not exist
  kParseError,       ///< a file or a string could not be parsed
  kNoSolution,       ///< an algorithm ran correctly and found no answer
  kInternal,         ///< a bug: an invariant did not hold
};

/// Human-readable name of an error code ("invalid argument", ...).
const char* to_string(ErrorCode code) noexcept;

/// An error: a code and one line of text meant for a person.
struct Error {
  ErrorCode code = ErrorCode::kInternal;
  std::string message;
};

/// What `value()`, `*r` and `r->` throw when the Result holds an error (and `error()` when it holds a value):
/// what() is the error's message ("unknown robot 'Panda' (known: ...)"), error() the whole Error. An unchecked
/// access thus reports why it failed — caught, or printed by std::terminate — instead of std::bad_variant_access.
class ResultError : public std::runtime_error {
 public:
  explicit ResultError(Error error) : std::runtime_error(error.message), error_(std::move(error)) {}
  const Error& error() const noexcept { return error_; }

 private:
  Error error_;
};

/// Either a value of type T or an Error. Check with `ok()` (or `if (r)`), then use `value()` / `*r`.
/// The accessors are checked: on an error they throw ResultError with its message (see above), so code that
/// knows a Result cannot fail (`*robot::builtin_robot("panda")`) may use it directly.
template <typename T>
class [[nodiscard]] Result {
 public:
  Result(T value) : v_(std::move(value)) {}      // NOLINT(google-explicit-constructor): implicit like std::expected
  Result(Error error) : v_(std::move(error)) {}  // NOLINT(google-explicit-constructor)

  bool ok() const noexcept { return v_.index() == 0; }
  explicit operator bool() const noexcept { return ok(); }

  const T& value() const& {
    check_value();
    return std::get<0>(v_);
  }
  T& value() & {
    check_value();
    return std::get<0>(v_);
  }
  T&& value() && {
    check_value();
    return std::get<0>(std::move(v_));
  }
  const T& operator*() const& { return value(); }
  T& operator*() & { return value(); }
  T&& operator*() && { return std::move(*this).value(); }
  const T* operator->() const { return &value(); }
  T* operator->() { return &value(); }

  /// The error; throws ResultError (kInternal) when the Result holds a value.
  const Error& error() const {
    if (ok()) throw ResultError(Error{ErrorCode::kInternal, "Result::error() called on a Result that holds a value"});
    return std::get<1>(v_);
  }

 private:
  void check_value() const {
    if (!ok()) throw ResultError(std::get<1>(v_));
  }
  std::variant<T, Error> v_;
};

/// Result of an operation that yields nothing but may fail.
class [[nodiscard]] Status {
 public:
  Status() = default;
  Status(Error error) : error_(std::move(error)) {}  // NOLINT(google-explicit-constructor)
  bool ok() const noexcept { return !error_.has_value(); }
  explicit operator bool() const noexcept { return ok(); }
  /// The error; throws ResultError (kInternal) when the Status is ok.
  const Error& error() const {
    if (ok()) throw ResultError(Error{ErrorCode::kInternal, "Status::error() called on an ok Status"});
    return *error_;
  }

 private:
  std::optional<Error> error_;
};

inline Error make_error(ErrorCode code, std::string message) { return Error{code, std::move(message)}; }

}  // namespace cellmate
