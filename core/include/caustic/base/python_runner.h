// Running the project's Python scripts (plots through matplotlib, report pages) from C++.
// The interpreter is $CAUSTIC_PYTHON when set, else the one found at configure time
// (CAUSTIC_PYTHON_DEFAULT, /usr/bin/python3 on Debian).
#pragma once

#include <string>
#include <vector>

namespace caustic {

struct PythonResult {
    int exitCode = -1;
    std::string output;  // stdout and stderr together
};

std::string pythonInterpreter();

// Runs `interpreter script args...` without a shell and waits for it.
PythonResult runPython(const std::string& script, const std::vector<std::string>& args);

// The folder the project's scripts are found under (they live beside the code that calls
// them, e.g. tolerance/report/...): $CAUSTIC_DATA_DIR when set, else the source tree recorded
// at configure time.
std::string projectDataDir();

}  // namespace caustic
