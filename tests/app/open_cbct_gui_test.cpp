// The window's Open and drag-and-drop take a CBCT the way the CLI does: by content (a DICOM file
// under any name, a DICOM folder) or as a NRRD/NIfTI volume; it becomes a new, unsaved case with
// that CBCT, and the CBCT stage reads it.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "app/case/pipeline.h"
#include "app/gui/load_job.h"
#include "fixtures/fixtures.h"

namespace fs = std::filesystem;
using namespace crownprep;

TEST(OpenCbct, ADicomFolderAndAnUnnamedDicomFileOpenAsANewCaseWithThatCbct) {
    const fs::path sample = fixtures::sample_case_dir(1);
    const fs::path series = sample / "cbct";
    ASSERT_TRUE(fs::is_directory(series));
    EXPECT_TRUE(gui::is_cbct_path(series));
    EXPECT_FALSE(gui::is_cbct_path(sample / "scan.stl"));
    EXPECT_FALSE(gui::is_cbct_path(sample / "case.json"));
    EXPECT_FALSE(gui::is_cbct_path(sample));  // a case folder holds no DICOM file itself

    auto opened = gui::load_paths({series});
    ASSERT_TRUE(opened) << opened.error().message;
    ASSERT_TRUE(opened->plan);
    EXPECT_TRUE(opened->case_file.empty()) << "a new case: nothing saved yet";
    EXPECT_EQ(opened->plan->doc().inputs.cbct, fs::absolute(series).lexically_normal());
    EXPECT_EQ(opened->plan->doc().view.tool, "cbct");
    app::PipelineOptions o;
    o.until = app::StageId::Cbct;
    for (const auto& r : app::run_pipeline(*opened->plan, o))
        EXPECT_NE(r.status, app::StageStatus::Failed)
            << app::stage_key(r.stage) << ": " << r.message;
    auto v = opened->plan->output<app::VolumeOutput>();
    ASSERT_TRUE(v && v->volume);
    EXPECT_GT(v->volume->num_voxels(), 1000u);

    // One slice copied under a name without an extension is still a CBCT (by its "DICM" magic).
    const fs::path dir = fixtures::temp_dir("open-cbct");
    fs::path first;
    for (const auto& e : fs::directory_iterator(series))
        if (first.empty() || e.path() < first) first = e.path();
    fs::copy_file(first, dir / "IM0001", fs::copy_options::overwrite_existing);
    EXPECT_TRUE(gui::is_cbct_path(dir / "IM0001"));
    std::ofstream(dir / "notes") << "not an image";
    EXPECT_FALSE(gui::is_cbct_path(dir / "notes"));
}
