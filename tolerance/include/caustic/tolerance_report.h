// The tolerance report folder (docs/tolerance.md):
//   report.html   self-contained page: nominal, typical and worst trials with difference
//                 maps, a histogram per metric, metrics and yield against precision, the
//                 sensitivity map (plots by matplotlib through tolerance/report/make_report.py)
//   report.json   every number of the page
//   trials.csv    one row per trial: set (study or sweep), precision_mm, trial, the metrics
//   images/       nominal, target, typical and worst caustics as linear EXR (W/mm^2), and as
//                 PNG views on one white level (the nominal's 99.9th percentile)
//   surfaces/     the typical and worst trials' surfaces, to render or export again
// report.json and trials.csv depend only on the inputs and the seed: byte-identical reruns.
#pragma once

#include <string>

#include "caustic/design_folder.h"
#include "caustic/tolerance_study.h"

namespace caustic {

// Another design of the same scene studied with the same options and seed (`caustic
// tolerance --compare`): a robust design's report compares it with the nominal one, or the
// other way round. report.json's "comparison" and the page's "Against the other design".
struct ToleranceComparison {
    const DesignFolder* design = nullptr;
    const ToleranceResult* result = nullptr;
};

// A design folder's robust-design record (summary.json's "robust"), null for a nominal
// design: report.json's "robust_design", said in the page's header.
nlohmann::json robustDesignRecord(const DesignFolder& design);

std::string toleranceReportJson(const ToleranceResult& result, const DesignFolder& design,
                                const ToleranceComparison& comparison = {});
std::string toleranceTrialsCsv(const ToleranceResult& result);

// Writes the folder (created when missing; each file atomically). Raises InputError when the
// folder cannot be written and std::runtime_error when the page's script fails (the JSON and
// CSV are written by then).
void writeToleranceReport(const ToleranceResult& result, const DesignFolder& design,
                          const std::string& folder, const ToleranceComparison& comparison = {});

// The page's script: projectDataDir()/tolerance/report/make_report.py.
std::string toleranceReportScript();

}  // namespace caustic
