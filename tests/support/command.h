// Running a command as a user would, for the tests that drive the `caustic` binary.
#pragma once

#include <filesystem>
#include <string>

namespace caustic::test {

// The whole file as bytes ("" when it cannot be read).
std::string slurp(const std::filesystem::path& p);

struct CommandResult {
    int code;  // exit status (-1: did not exit normally)
    std::string out, err;
};

// An empty folder for the running test: temp/<prefix><test name>_<pid>, made anew.
std::filesystem::path freshTestDir(const std::string& prefix);

// Runs `command` through the shell with stdout and stderr captured in `dir`.
CommandResult runCommand(const std::string& command, const std::filesystem::path& dir);

}  // namespace caustic::test
