// The tool table and the context tools work through.

#include "app/gui/plan_view.h"
#include "app/gui/tools/tool.h"

namespace crownprep::gui {

void ToolContext::edit(const std::string& label, const std::function<void(app::Case&)>& change) {
    edit_document(state_, label, change);
}

void ToolContext::change(const std::function<void(app::Case&)>& change) {
    if (!state_.history.editing()) {
        edit("edit", change);
        return;
    }
    state_.plan.edit(change);
}

void ToolContext::begin_edit(const std::string& label) { state_.history.begin(label, state_.plan); }

void ToolContext::end_edit() { state_.history.commit(state_.plan); }

geo::Result<void> ToolContext::run_stage(app::StageId stage, const std::string& label) {
    return run_stage_now(state_, stage, label);
}

geo::Result<void> Tool::run_action(ToolContext&, const std::string& name,
                                   const std::vector<std::string>&) {
    return geo::make_error(geo::ErrorCode::InvalidInput,
                           std::string("tool '") + key() + "' has no action '" + name + "'");
}

ToolSet::ToolSet() {
    tools_.push_back(make_view_tool());
    tools_.push_back(make_cbct_tool());
    tools_.push_back(make_register_tool());
    tools_.push_back(make_margin_tool());
    tools_.push_back(make_axis_tool());
    tools_.push_back(make_design_tool());
    tools_.push_back(make_evaluation_tool());
    tools_.push_back(make_laser_tool());
}

ToolSet::~ToolSet() = default;

Tool* ToolSet::find(std::string_view key) const {
    for (const auto& t : tools_)
        if (key == t->key()) return t.get();
    return nullptr;
}

Tool* ToolSet::owner_of_action(std::string_view name) const {
    for (const auto& t : tools_)
        for (const auto& a : t->actions())
            if (name == a.name) return t.get();
    return nullptr;
}

Tool& ToolSet::active(const AppState& state) const {
    if (Tool* t = find(state.active_tool)) return *t;
    return *tools_.front();
}

}  // namespace crownprep::gui
