#include "caustic/base/python_runner.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <sstream>

extern char** environ;

#ifndef CAUSTIC_PYTHON_DEFAULT
#define CAUSTIC_PYTHON_DEFAULT "/usr/bin/python3"
#endif
#ifndef CAUSTIC_DATA_DEFAULT
#define CAUSTIC_DATA_DEFAULT ""
#endif

namespace caustic {

std::string pythonInterpreter() {
    const char* env = std::getenv("CAUSTIC_PYTHON");
    return env && *env ? env : CAUSTIC_PYTHON_DEFAULT;
}

std::string projectDataDir() {
    const char* env = std::getenv("CAUSTIC_DATA_DIR");
    return env && *env ? env : CAUSTIC_DATA_DEFAULT;
}

PythonResult runPython(const std::string& script, const std::vector<std::string>& args) {
    PythonResult result;
    char logName[] = "/tmp/caustic-python-XXXXXX";
    const int logFd = ::mkstemp(logName);
    if (logFd < 0) return result;
    const std::string python = pythonInterpreter();
    std::vector<std::string> argv{python, script};
    argv.insert(argv.end(), args.begin(), args.end());
    std::vector<char*> cargv;
    for (auto& a : argv) cargv.push_back(a.data());
    cargv.push_back(nullptr);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_adddup2(&fa, logFd, STDOUT_FILENO);
    posix_spawn_file_actions_adddup2(&fa, logFd, STDERR_FILENO);
    pid_t pid;
    const int rc = posix_spawn(&pid, python.c_str(), &fa, nullptr, cargv.data(), environ);
    posix_spawn_file_actions_destroy(&fa);
    if (rc == 0) {
        int status = 0;
        ::waitpid(pid, &status, 0);
        result.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    } else {
        result.output = "cannot start " + python;
    }
    ::close(logFd);
    std::ifstream in(logName);
    std::stringstream ss;
    ss << in.rdbuf();
    result.output += ss.str();
    ::unlink(logName);
    return result;
}

}  // namespace caustic
