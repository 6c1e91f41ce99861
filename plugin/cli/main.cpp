// caustic: design freeform reflectors and refractors that cast a chosen light pattern.
// Bad input prints one line "caustic: error: FILE: /json/pointer: what was expected" and
// exits with code 2; nothing is written in that case.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <string>

#include "caustic/base/error.h"
#include "commands.h"
#include "mpi_ranks.h"

int main(int argc, char** argv) {
    CLI::App app{"caustic: freeform caustic surfaces (reflectors, refractors) from a target image"};
    app.require_subcommand(1);
    app.set_version_flag("--version", "caustic 0.1.0");
    caustic::cli::addRenderCommand(app);
    caustic::cli::addInfoCommand(app);
    caustic::cli::addDesignCommand(app);
    caustic::cli::addBatchCommand(app);
    caustic::cli::addExportCommand(app);
    caustic::cli::addBenchCommand(app);
    caustic::cli::addToleranceCommand(app);
    // Only the tolerance study, the batch and a robust design share their work among the
    // processes of an MPI launcher; any other command would run whole in each of them,
    // writing the same files.
    const std::string command = argc < 2 ? "" : argv[1];
    if (caustic::cli::launchedByMpi() && command != "tolerance" && command != "batch" &&
        command != "design") {
        std::fprintf(stderr,
                     "caustic: error: under mpirun only `caustic tolerance`, `caustic batch` and "
                     "`caustic design --robust` share their work among processes; run "
                     "`caustic %s` without mpirun\n",
                     command.c_str());
        return 2;
    }
    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForAllHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForVersion& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        std::fprintf(stderr, "caustic: error: %s\n", e.what());
        return 2;
    } catch (const caustic::InputError& e) {
        // One line, whatever the message quotes from the input.
        std::string line = e.what();
        for (char& c : line)
            if (c == '\n' || c == '\r') c = ' ';
        std::fprintf(stderr, "caustic: error: %s\n", line.c_str());
        return 2;
    } catch (const std::bad_alloc&) {
        std::fprintf(stderr, "caustic: error: out of memory\n");
        return 2;
    } catch (const std::exception& e) {  // e.g. a CUDA failure, a report script: not the input
        std::fprintf(stderr, "caustic: error: %s\n", e.what());
        return 1;
    }
    return 0;
}
