#pragma once
// Report: the non-fatal things an operation wants the user to know (repairs made, items skipped).

#include <string>
#include <vector>

namespace crownprep::geo {

struct Report {
    std::vector<std::string> warnings;  ///< de-duplicated, in the order first seen

    /// Adds a warning unless the same text is already there.
    void warn(std::string message);
    /// Appends another report's warnings (de-duplicated).
    void merge(const Report& other);
    bool empty() const { return warnings.empty(); }
};

}  // namespace crownprep::geo
