#pragma once
// Runs the real `crownprep` executable (CROWNPREP_BINARY) the way a user does, for the CLI tests.

#include <array>
#include <cstdio>
#include <string>
#include <sys/wait.h>

namespace crownprep::clitest {

struct RunResult {
    int exit_code = -1;  ///< the process's exit status; -1 when it did not exit normally
    std::string out;     ///< stdout and stderr together
};

/// Runs `crownprep ARGUMENTS` through the shell (so ARGUMENTS must be quoted as for sh).
/// `with_stderr` false drops stderr, so `out` is stdout alone (JSON to parse).
inline RunResult run_crownprep(const std::string& arguments, bool with_stderr = true) {
    const std::string command = std::string("'") + CROWNPREP_BINARY + "' " + arguments +
                                (with_stderr ? " 2>&1" : " 2>/dev/null");
    RunResult r;
    FILE* pipe = ::popen(command.c_str(), "r");
    if (!pipe) return r;
    std::array<char, 4096> buffer{};
    std::size_t n = 0;
    while ((n = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0)
        r.out.append(buffer.data(), n);
    const int status = ::pclose(pipe);
    r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return r;
}

/// `text` in single quotes for sh (paths, point lists).
inline std::string sh_quote(const std::string& text) {
    std::string q = "'";
    for (char c : text) {
        if (c == '\'')
            q += "'\\''";
        else
            q += c;
    }
    return q + "'";
}

}  // namespace crownprep::clitest
