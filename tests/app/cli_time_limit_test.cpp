// The time limit every headless command runs under (app/cli/time_limit.h): past it the command
// stops with exit code 4 and a message naming the limit, what it was writing is gone and the
// outputs that were there before are byte for byte unchanged; within it nothing changes.

#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <set>
#include <string>
#include <thread>

#include "app/cli/output_batch.h"
#include "app/cli/time_limit.h"
#include "app/run_crownprep.h"
#include "fixtures/fixtures.h"
#include "geometry/io/atomic_file.h"

namespace fs = std::filesystem;
using crownprep::fixtures::read_bytes;
using crownprep::fixtures::listing;
namespace geo = crownprep::geo;
namespace cli = crownprep::cli;
using crownprep::clitest::run_crownprep;
using crownprep::clitest::sh_quote;
using crownprep::fixtures::temp_dir;

TEST(TimeLimit, DefaultsAndTheOptionLeavesTheCommandsArguments) {
    EXPECT_EQ(cli::default_time_limit_s("laser"), 600.0);
    EXPECT_EQ(cli::default_time_limit_s("run"), 600.0);
    EXPECT_EQ(cli::default_time_limit_s("study"), 3600.0);
    EXPECT_EQ(cli::default_time_limit_s("gui"), 0.0);

    ::unsetenv("CROWNPREP_TIME_LIMIT");
    cli::Args args{"--out", "x", "--time-limit", "2.5", "--seed", "3"};
    auto limit = cli::take_time_limit(args, "sample");
    ASSERT_TRUE(limit) << limit.error().message;
    EXPECT_EQ(*limit, 2.5);
    EXPECT_EQ(args, (cli::Args{"--out", "x", "--seed", "3"}));

    cli::Args none{"--out", "x"};
    EXPECT_EQ(*cli::take_time_limit(none, "study"), 3600.0);

    for (const char* bad : {"abc", "-1", "1e9"}) {
        cli::Args a{"--time-limit", bad};
        auto r = cli::take_time_limit(a, "info");
        ASSERT_FALSE(r) << bad;
        EXPECT_NE(r.error().message.find("time-limit"), std::string::npos) << r.error().message;
    }
    cli::Args missing{"--time-limit"};
    EXPECT_FALSE(cli::take_time_limit(missing, "info"));
}

TEST(TimeLimit, ACommandPastItsLimitStopsAndLeavesTheEarlierOutputUnchanged) {
    const fs::path dir = temp_dir("time_limit_sample");
    const fs::path out = dir / "sample";
    // A whole sample first: what a stopped replacement must leave as it was.
    auto first = run_crownprep("sample --out " + sh_quote(out.string()) + " --time-limit 0");
    ASSERT_EQ(first.exit_code, 0) << first.out;
    const std::string case_before = read_bytes(out / "case.json");
    const auto files_before = listing(out);

    // Generating the sample takes seconds; stopped after 0.3 s it is half way.
    auto stopped = run_crownprep("sample --force --out " + sh_quote(out.string()) +
                                 " --time-limit 0.3");
    EXPECT_EQ(stopped.exit_code, cli::kExitTimeLimit) << stopped.out;
    EXPECT_NE(stopped.out.find("stopped after 0.3 s, its time limit"), std::string::npos)
        << stopped.out;
    EXPECT_EQ(read_bytes(out / "case.json"), case_before);
    EXPECT_EQ(listing(out), files_before);
    EXPECT_EQ(listing(dir), std::set<std::string>{"sample"});  // no .partial folder left

    // The environment variable sets it too; a new folder then never appears.
    auto by_env = run_crownprep("sample --out " + sh_quote((dir / "fresh").string()),
                                /*with_stderr=*/true);
    ASSERT_EQ(by_env.exit_code, 0) << by_env.out;  // the default (600 s) is plenty
    ::setenv("CROWNPREP_TIME_LIMIT", "0.3", 1);
    auto env_stopped = run_crownprep("sample --out " + sh_quote((dir / "other").string()));
    ::unsetenv("CROWNPREP_TIME_LIMIT");
    EXPECT_EQ(env_stopped.exit_code, cli::kExitTimeLimit) << env_stopped.out;
    EXPECT_FALSE(fs::exists(dir / "other"));
    EXPECT_EQ(listing(dir), (std::set<std::string>{"fresh", "sample"}));
}

TEST(TimeLimit, ABadValueIsAUsageError) {
    auto r = run_crownprep("info nothing.stl --time-limit soon");
    EXPECT_EQ(r.exit_code, cli::kExitUsage) << r.out;
    EXPECT_NE(r.out.find("--time-limit"), std::string::npos) << r.out;
}

// In process: a stop while a batch is staged but not committed removes the staging folder and
// leaves the old file (the watchdog ends the process, so this runs in a death test's child).
TEST(TimeLimitDeathTest, AStopRemovesAStagedBatchAndKeepsTheOldFile) {
    GTEST_FLAG_SET(death_test_style, "threadsafe");
    const fs::path dir = temp_dir("time_limit_batch");
    ASSERT_TRUE(geo::write_text_atomically(dir / "a.txt", "old a"));
    EXPECT_EXIT(
        {
            cli::OutputBatch batch;
            (void)batch.write(dir / "a.txt", [](const fs::path& p) {
                return geo::write_text_atomically(p, "new a");
            });
            const cli::TimeLimit limit(0.05, "test");
            std::this_thread::sleep_for(std::chrono::seconds(5));
            std::exit(0);  // not reached: the limit stops it first
        },
        ::testing::ExitedWithCode(cli::kExitTimeLimit), "stopped after 0.05 s");
    EXPECT_EQ(read_bytes(dir / "a.txt"), "old a");
    EXPECT_EQ(listing(dir), std::set<std::string>{"a.txt"});
}

TEST(TimeLimit, ACommandWithinItsLimitIsUntouched) {
    {
        const cli::TimeLimit limit(60.0, "test");  // ends at once when destroyed
    }
    auto r = run_crownprep("--version --time-limit 5");
    EXPECT_EQ(r.exit_code, 0) << r.out;
}
