#pragma once
// Plan: the case document plus the typed output of every stage, and which outputs are stale.
//
// Every output is stamped with the content id of what it was computed from: a hash of the
// document parts and parameters its stage reads and of the ids of its upstream outputs. An
// output is stale when that stamp differs from what its inputs give now, or when an upstream
// output is stale. The ids are content hashes, not counters, so they survive saving and
// reopening: a saved result whose inputs did not change is current again when the case opens.

#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "app/case/case_file.h"
#include "app/case/stage_id.h"
#include "app/case/stage_outputs.h"
#include "geometry/core/progress.h"
#include "geometry/core/report.h"
#include "geometry/core/result.h"

namespace crownprep::app {

using ContentId = std::uint64_t;

/// The parts of the document a stage can read (besides its parameters).
enum class DocPart : std::uint8_t {
    ScanFile,
    CbctFile,
    CtMeshFile,
    ToothFile,
    RegistrationPicks,
    MarginPicks,
    AxisOrigin,
    SegmentationSeed,
    Orientation,
    Count
};
inline constexpr std::size_t kDocPartCount = static_cast<std::size_t>(DocPart::Count);

/// One stage's stored result.
struct StageSlot {
    StageValue value;           ///< monostate: never computed (or cleared)
    ContentId input_id = 0;     ///< what it was computed from
    double seconds = 0;         ///< how long the computation took
    std::vector<std::string> warnings;
    /// Unique per stored value in this process (never reused): the window rebuilds what it
    /// shows of a stage when this changes.
    std::uint64_t revision = 0;
    bool empty() const { return std::holds_alternative<std::monostate>(value); }
};

/// The document and all slots: what undo and redo restore (outputs are shared, never copied).
struct PlanSnapshot {
    Case doc;
    std::array<StageSlot, kStageCount> slots;
};

/// A run of one stage prepared from the plan: its inputs captured (shared outputs, copied picks
/// and parameters), runnable on any thread. `work` returns the output to store under `input_id`.
struct StageRun {
    StageId stage{};
    ContentId input_id = 0;
    std::function<geo::Result<StageValue>(const geo::Progress&, geo::Report&)> work;
};

/// Ground truth of a sample case (truth.json), for read-outs and tests; not an input of any stage.
struct CaseTruth {
    Eigen::Isometry3d ct_to_scan = Eigen::Isometry3d::Identity();
    Eigen::Vector3d axis_origin = Eigen::Vector3d::Zero();
    Eigen::Vector3d axis_direction = Eigen::Vector3d::UnitZ();
    std::vector<Eigen::Vector3d> margin;
};

class Plan {
  public:
    Plan() { refresh_ids(); }
    explicit Plan(Case doc);

    const Case& doc() const { return doc_; }
    /// Replaces the whole document (open, undo/redo); outputs stay and go stale as they must.
    void set_document(Case doc);
    /// Edits the document in place: `f(Case&)`; ids are recomputed afterwards.
    template <class F>
    void edit(F&& f) {
        f(doc_);
        refresh_ids();
    }

    const StageSlot& slot(StageId s) const { return slots_[index(s)]; }
    bool has(StageId s) const { return !slot(s).empty(); }
    /// The output of the stage that produces T, or null.
    template <class T>
    std::shared_ptr<const T> output() const {
        for (const auto& s : slots_)
            if (auto p = std::get_if<std::shared_ptr<const T>>(&s.value)) return *p;
        return nullptr;
    }

    /// The id an output computed from the current inputs would carry.
    ContentId expected_input_id(StageId s) const;
    /// No output, an output computed from other inputs, or an upstream stage is stale.
    bool stale(StageId s) const;
    /// The stages whose outputs `s` reads, for the current document (it may take a file instead
    /// of an upstream stage, e.g. inputs.tooth instead of the fusion's inputs).
    std::vector<StageId> upstream(StageId s) const;

    /// Stores an output computed from inputs `input_id` (normally StageRun::input_id).
    void store(StageId s, StageValue value, ContentId input_id, double seconds = 0,
               std::vector<std::string> warnings = {});
    void clear(StageId s);

    PlanSnapshot snapshot() const { return {doc_, slots_}; }
    void restore(const PlanSnapshot& snap);

    /// The frames through the current registration (identity before one).
    Frames frames() const;
    /// The occlusal direction in the scan frame: the case's, else the scan stage's estimate,
    /// else +z.
    Eigen::Vector3d occlusal() const;

    /// The sample's ground truth when inputs.truth names a readable truth.json.
    const std::optional<CaseTruth>& truth() const { return truth_; }

    /// The id of one document part (a hash of its content; files: path, size and time).
    ContentId part_id(DocPart p) const { return part_ids_[static_cast<std::size_t>(p)]; }

  private:
    void refresh_ids();
    /// Content hash of a file or of a folder's files, cached by path, size and time.
    ContentId file_id(const std::filesystem::path& p) const;
    Case doc_;
    std::array<StageSlot, kStageCount> slots_;
    std::array<ContentId, kDocPartCount> part_ids_{};
    std::filesystem::path truth_file_;
    std::optional<CaseTruth> truth_;
    mutable std::map<std::string, ContentId> file_hashes_;
};

/// 64-bit FNV-1a over bytes, chained: the content ids.
ContentId hash_bytes(const void* data, std::size_t size, ContentId seed = 0xcbf29ce484222325ull);
ContentId hash_text(std::string_view text, ContentId seed = 0xcbf29ce484222325ull);

/// Reads a sample's truth.json. Errors: Io, InvalidInput.
[[nodiscard]] geo::Result<CaseTruth> read_truth(const std::filesystem::path& file);

}  // namespace crownprep::app
