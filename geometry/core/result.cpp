#include "geometry/core/result.h"

namespace crownprep::geo {

const char* to_string(ErrorCode code) {
    switch (code) {
        case ErrorCode::Io: return "i/o error";
        case ErrorCode::InvalidInput: return "invalid input";
        case ErrorCode::Unsupported: return "unsupported";
        case ErrorCode::NotFound: return "not found";
        case ErrorCode::SolverFailed: return "solver failed";
        case ErrorCode::Cancelled: return "cancelled";
        case ErrorCode::Internal: return "internal error";
    }
    return "unknown error";
}

}  // namespace crownprep::geo
