#pragma once
// Result<T>: a value or an Error, for everything that depends on user data or files.
// Hand-rolled because std::expected is C++23. Exceptions never cross the geometry API.

#include <string>
#include <type_traits>
#include <utility>
#include <variant>

namespace crownprep::geo {

enum class ErrorCode {
    Io,            ///< a file could not be opened, read, written or renamed
    InvalidInput,  ///< the data is malformed, out of range, or violates a precondition
    Unsupported,   ///< a valid input the code does not handle (format variant, option)
    NotFound,      ///< something asked for is not there (series UID, field, face)
    SolverFailed,  ///< a numerical solve did not succeed
    Cancelled,     ///< the user cancelled a long operation
    Internal,      ///< a bug: an invariant that should hold did not
};

/// A readable name for an error code ("invalid input"), for messages and JSON.
const char* to_string(ErrorCode code);

struct Error {
    ErrorCode code = ErrorCode::Internal;
    std::string message;  ///< what failed, where (file, field, index) and what to try
};

template <class T>
class [[nodiscard]] Result {
public:
    Result(T value) : storage_(std::move(value)) {}  // NOLINT: implicit by design
    Result(Error error) : storage_(std::move(error)) {}  // NOLINT

    bool has_value() const { return storage_.index() == 0; }
    explicit operator bool() const { return has_value(); }

    T& value() & { return std::get<0>(storage_); }
    const T& value() const& { return std::get<0>(storage_); }
    T&& value() && { return std::get<0>(std::move(storage_)); }
    T& operator*() & { return value(); }
    const T& operator*() const& { return value(); }
    T&& operator*() && { return std::move(*this).value(); }
    T* operator->() { return &value(); }
    const T* operator->() const { return &value(); }

    const Error& error() const { return std::get<1>(storage_); }

private:
    std::variant<T, Error> storage_;
};

template <>
class [[nodiscard]] Result<void> {
public:
    Result() = default;
    Result(Error error) : error_(std::move(error)), ok_(false) {}  // NOLINT
    bool has_value() const { return ok_; }
    explicit operator bool() const { return ok_; }
    const Error& error() const { return error_; }

private:
    Error error_{};
    bool ok_ = true;
};

/// Shorthand for `return Error{code, message}` in functions returning Result<...>.
inline Error make_error(ErrorCode code, std::string message) { return Error{code, std::move(message)}; }

}  // namespace crownprep::geo
