// The registry of writes in flight: what a stop removes, and that finished writes leave nothing
// registered.

#include <gtest/gtest.h>

#include <fstream>

#include "fixtures/fixtures.h"
#include "geometry/io/atomic_file.h"
#include "geometry/io/in_flight_writes.h"

namespace fs = std::filesystem;
using namespace crownprep::geo;

TEST(InFlightWrites, AStopRemovesRegisteredFilesAndFoldersOnly) {
    const fs::path dir = crownprep::fixtures::temp_dir("in_flight");
    std::ofstream(dir / "kept.txt") << "kept";
    {
        const InFlightPath file(dir / "out.stl.tmp.1");
        const InFlightPath folder(dir / "run.partial-1");
        std::ofstream(dir / "out.stl.tmp.1") << "half";
        fs::create_directories(dir / "run.partial-1" / "inner");
        std::ofstream(dir / "run.partial-1" / "inner" / "x") << "x";
        const auto placing = lock_placement();
        EXPECT_EQ(remove_in_flight_paths(), 2u);
    }
    EXPECT_FALSE(fs::exists(dir / "out.stl.tmp.1"));
    EXPECT_FALSE(fs::exists(dir / "run.partial-1"));
    EXPECT_TRUE(fs::exists(dir / "kept.txt"));
    // Out of scope: unregistered.
    EXPECT_EQ(remove_in_flight_paths(), 0u);
}

TEST(InFlightWrites, AtomicWritesUnregisterWhetherTheySucceedOrFail) {
    const fs::path dir = crownprep::fixtures::temp_dir("in_flight_atomic");
    ASSERT_TRUE(write_text_atomically(dir / "a.txt", "a"));
    auto failed = write_atomically(dir / "b.txt", [](const fs::path& tmp) -> Result<void> {
        std::ofstream(tmp) << "half";
        EXPECT_TRUE(fs::exists(tmp));
        return Error{ErrorCode::Io, "disk full"};
    });
    EXPECT_FALSE(failed);
    // Meanwhile registered: a stop in the writer removes the temporary.
    auto stopped = write_atomically(dir / "c.txt", [](const fs::path& tmp) -> Result<void> {
        std::ofstream(tmp) << "half";
        EXPECT_EQ(remove_in_flight_paths(), 1u);
        EXPECT_FALSE(fs::exists(tmp));
        return {};
    });
    EXPECT_FALSE(stopped);  // the temporary it would rename is gone: no half file appears
    EXPECT_FALSE(fs::exists(dir / "c.txt"));
    EXPECT_EQ(remove_in_flight_paths(), 0u);
    // Only the finished file: no temporaries.
    EXPECT_EQ(fs::directory_iterator(dir)->path().filename(), "a.txt");
    EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
}
