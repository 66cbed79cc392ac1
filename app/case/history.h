#pragma once
// Undo and redo of every edit of a plan: picks added, moved and deleted, cuts, registrations,
// parameter changes. A step holds the plan's state before and after the edit; the outputs in it
// are shared pointers to immutable results, so a step costs a few kilobytes, never a mesh copy.
// A slider drag is one step: begin() when it starts, commit() when it ends.

#include <cstddef>
#include <deque>
#include <optional>
#include <string>

#include "app/case/plan.h"

namespace crownprep::app {

class EditHistory {
  public:
    explicit EditHistory(std::size_t max_steps = 64) : max_steps_(max_steps) {}

    /// Records one finished edit. Clears the redo side.
    void record(std::string label, PlanSnapshot before, PlanSnapshot after);
    /// Starts an edit that spans several changes (a drag): the state now is its "before".
    /// A begin() while one is open keeps the first.
    void begin(std::string label, const Plan& plan);
    /// Ends the open edit with the plan's state now as its "after" (no step when nothing changed).
    void commit(const Plan& plan);
    bool editing() const { return pending_.has_value(); }

    bool can_undo() const { return !undo_.empty(); }
    bool can_redo() const { return !redo_.empty(); }
    /// The label of the step undo() / redo() would take ("move margin point 3").
    std::string undo_label() const { return can_undo() ? undo_.back().label : std::string(); }
    std::string redo_label() const { return can_redo() ? redo_.back().label : std::string(); }
    /// Restores the state before the last step; returns its label (nullopt: nothing to undo).
    std::optional<std::string> undo(Plan& plan);
    std::optional<std::string> redo(Plan& plan);
    void clear();
    std::size_t undo_steps() const { return undo_.size(); }

  private:
    struct Step {
        std::string label;
        PlanSnapshot before, after;
    };
    std::size_t max_steps_;
    std::deque<Step> undo_, redo_;
    std::optional<Step> pending_;
};

}  // namespace crownprep::app
