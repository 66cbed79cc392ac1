#include "app/case/history.h"

namespace crownprep::app {

namespace {

bool same_state(const PlanSnapshot& a, const PlanSnapshot& b) {
    if (!a.doc.same_document(b.doc)) return false;
    for (std::size_t i = 0; i < kStageCount; ++i)
        if (a.slots[i].revision != b.slots[i].revision) return false;
    return true;
}

}  // namespace

void EditHistory::record(std::string label, PlanSnapshot before, PlanSnapshot after) {
    if (same_state(before, after)) return;
    undo_.push_back(Step{std::move(label), std::move(before), std::move(after)});
    while (undo_.size() > max_steps_) undo_.pop_front();
    redo_.clear();
}

void EditHistory::begin(std::string label, const Plan& plan) {
    if (pending_) return;
    pending_ = Step{std::move(label), plan.snapshot(), {}};
}

void EditHistory::commit(const Plan& plan) {
    if (!pending_) return;
    Step s = std::move(*pending_);
    pending_.reset();
    record(std::move(s.label), std::move(s.before), plan.snapshot());
}

std::optional<std::string> EditHistory::undo(Plan& plan) {
    if (pending_) commit(plan);
    if (undo_.empty()) return std::nullopt;
    Step s = std::move(undo_.back());
    undo_.pop_back();
    plan.restore(s.before);
    std::string label = s.label;
    redo_.push_back(std::move(s));
    return label;
}

std::optional<std::string> EditHistory::redo(Plan& plan) {
    if (pending_) commit(plan);
    if (redo_.empty()) return std::nullopt;
    Step s = std::move(redo_.back());
    redo_.pop_back();
    plan.restore(s.after);
    std::string label = s.label;
    undo_.push_back(std::move(s));
    return label;
}

void EditHistory::clear() {
    undo_.clear();
    redo_.clear();
    pending_.reset();
}

}  // namespace crownprep::app
