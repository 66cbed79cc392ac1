#include "app/gui/stage_runner.h"

#include <chrono>

namespace crownprep::gui {

std::vector<std::shared_ptr<const geo::TriMesh>> meshes_of(const app::StageValue& v) {
    std::vector<std::shared_ptr<const geo::TriMesh>> out;
    auto add = [&](const app::MeshPtr& m) {
        if (m) out.push_back(m);
    };
    std::visit(
        [&](const auto& p) {
            using T = std::decay_t<decltype(p)>;
            if constexpr (std::is_same_v<T, std::shared_ptr<const app::ScanOutput>>) add(p->mesh);
            else if constexpr (std::is_same_v<T, std::shared_ptr<const app::CtToothOutput>>) {
                add(p->tooth);
                add(p->pulp);
            } else if constexpr (std::is_same_v<T, std::shared_ptr<const app::ScanCrownOutput>>) {
                add(p->crown);
                add(p->gingiva);
            } else if constexpr (std::is_same_v<T, std::shared_ptr<const app::FusionOutput>>) {
                add(p->tooth);
                add(p->pulp);
            } else if constexpr (std::is_same_v<T, std::shared_ptr<const app::ClinicalCrownOutput>>) {
                add(p->crown);
                add(p->root);
            }
        },
        v);
    return out;
}

StageRunner::~StageRunner() {
    cancel_all();
    join_all();
}

void StageRunner::start(app::StageRun run, std::string label, bool record_undo) {
    cancel(run.stage);
    auto job = std::make_unique<Job>();
    job->stage = run.stage;
    job->input_id = run.input_id;
    job->label = label;
    Job* j = job.get();
    {
        std::lock_guard lock(mutex_);
        jobs_.push_back(std::move(job));
    }
    j->thread = std::thread([j, run = std::move(run), label = std::move(label), record_undo]() mutable {
        geo::Progress progress;
        progress.cancel = &j->cancel;
        progress.on_progress = [j](double f, std::string_view phase) {
            j->progress.store(static_cast<float>(std::clamp(f, 0.0, 1.0)));
            if (!phase.empty()) {
                std::lock_guard lock(j->mutex);
                j->phase = std::string(phase);
            }
        };
        FinishedStage out;
        out.label = label;
        out.record_undo = record_undo;
        geo::Report report;
        const auto t0 = std::chrono::steady_clock::now();
        try {
            out.value = run.work(progress, report);
            if (out.value && !j->cancel.load()) {
                progress.report(0.97, "preparing the view");
                for (auto& m : meshes_of(*out.value)) out.display.emplace_back(m, make_display_mesh(*m));
            }
        } catch (const std::exception& e) {  // a worker must never take the app down
            out.value = geo::make_error(geo::ErrorCode::Internal, label + " failed: " + e.what());
        }
        out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        out.warnings = report.warnings;
        run.work = nullptr;
        out.run = std::move(run);
        {
            std::lock_guard lock(j->mutex);
            j->result = std::move(out);
        }
        j->done.store(true);
    });
}

const StageRunner::Job* StageRunner::active(app::StageId stage) const {
    for (const auto& j : jobs_)
        if (j->stage == stage && !j->cancel.load() && !j->done.load()) return j.get();
    return nullptr;
}

void StageRunner::cancel(app::StageId stage) {
    std::lock_guard lock(mutex_);
    for (auto& j : jobs_)
        if (j->stage == stage) j->cancel.store(true);
}

void StageRunner::cancel_all() {
    std::lock_guard lock(mutex_);
    for (auto& j : jobs_) j->cancel.store(true);
}

void StageRunner::join_all() {
    std::lock_guard lock(mutex_);
    for (auto& j : jobs_)
        if (j->thread.joinable()) j->thread.join();
    jobs_.clear();
}

bool StageRunner::running(app::StageId stage) const {
    std::lock_guard lock(mutex_);
    return active(stage) != nullptr;
}

bool StageRunner::any_running() const {
    std::lock_guard lock(mutex_);
    for (const auto& j : jobs_)
        if (!j->done.load() && !j->cancel.load()) return true;
    return false;
}

bool StageRunner::any_pending() const {
    std::lock_guard lock(mutex_);
    for (const auto& j : jobs_)
        if (!j->cancel.load()) return true;
    return false;
}

float StageRunner::progress(app::StageId stage) const {
    std::lock_guard lock(mutex_);
    const Job* j = active(stage);
    return j ? j->progress.load() : 0.0f;
}

std::string StageRunner::phase(app::StageId stage) const {
    std::lock_guard lock(mutex_);
    const Job* j = active(stage);
    if (!j) return {};
    std::lock_guard inner(const_cast<Job*>(j)->mutex);
    return j->phase;
}

std::string StageRunner::label(app::StageId stage) const {
    std::lock_guard lock(mutex_);
    const Job* j = active(stage);
    return j ? j->label : std::string();
}

std::optional<app::ContentId> StageRunner::running_input(app::StageId stage) const {
    std::lock_guard lock(mutex_);
    const Job* j = active(stage);
    if (!j) return std::nullopt;
    return j->input_id;
}

std::vector<FinishedStage> StageRunner::collect() {
    std::vector<FinishedStage> out;
    std::lock_guard lock(mutex_);
    for (auto it = jobs_.begin(); it != jobs_.end();) {
        Job& j = **it;
        if (!j.done.load()) {
            ++it;
            continue;
        }
        if (j.thread.joinable()) j.thread.join();
        if (!j.cancel.load() && j.result) out.push_back(std::move(*j.result));
        it = jobs_.erase(it);
    }
    return out;
}

}  // namespace crownprep::gui
