#pragma once
// The study's files: measurements.csv (one row per preparation and measurement), summary.json,
// report.md (the paper's tables set beside the paper's figures) and the PNG plots of the errors
// per case per standard (like the paper's Figs 10–12), plus each preparation's METRICS.json.

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "geometry/core/result.h"
#include "geometry/study/study.h"

namespace crownprep::geo {

struct StudyReportOptions {
    std::string title = "Accuracy study";
    /// What produced the preparations and the cases, for the report's first lines.
    std::string description;
    bool plots = true;
    bool evaluations = true;  ///< write evaluations/<case>__std<k>.json (with metrics kept)
};

/// measurements.csv: case,standard,parameter,sample,design,measured,error,abs_error (error =
/// measured − design; convergence in degrees, lengths in mm; successful preparations only).
std::string measurements_csv(const StudyResult& study);

/// summary.json: the cases, standards, every preparation's per-parameter error (or its failure),
/// and per parameter the error statistics, the ANOVA, Levene's test and the t tests, with the
/// paper's figures under "paper".
std::string summary_json(const StudyResult& study);

/// report.md (GitHub-flavoured Markdown) referring to the figure files by name.
std::string report_markdown(const StudyResult& study, const StudyReportOptions& options = {});

/// Markdown setting several studies' error statistics side by side with the paper's (e.g. the
/// sample morphologies and the real crowns).
std::string comparison_markdown(
    const std::vector<std::pair<std::string, const StudyResult*>>& studies);

/// The figure file names, in parameter order.
const char* figure_file_name(int parameter);

/// Writes every file into `dir` (created if missing), each atomically.
/// Errors: Io (the folder cannot be created, a file cannot be written).
[[nodiscard]] Result<void> write_study_report(const StudyResult& study,
                                              const std::filesystem::path& dir,
                                              const StudyReportOptions& options = {});

}  // namespace crownprep::geo
