// A design run: the scene's optimizer settings, the objective built from the scene's target,
// calibration, the optimizer loop. Front ends (the CLI, the Python module, the FreeCAD
// workbench) call runDesign and write the results themselves.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "caustic/annealing.h"
#include "caustic/bspline.h"
#include "caustic/image.h"
#include "caustic/multires.h"
#include "caustic/optimizer.h"
#include "caustic/renderer.h"
#include "caustic/scene.h"
#include "caustic/spsa.h"

namespace caustic {

enum class OptimizerMethod { Spsa, Annealing };

// SPSA in Gauss-Newton coordinates (preconditioner.h), refreshed every refreshEvery
// iterations at the current point (0: computed once at the start).
struct PreconditionerConfig {
    bool enabled = false;
    int refreshEvery = 1000;
    double regularization = 1e-4;
    double probeMm = NAN;  // NaN: 0.1% of the control pitch
};

struct DesignConfig {
    OptimizerMethod method = OptimizerMethod::Spsa;
    SpsaSettings spsa;
    AnnealingSettings annealing;
    // Coarse levels of the multi-resolution parametrization (multires.h); empty: plain heights.
    std::vector<MultiresLevel> multires;
    // Jacobi scaling of the heights from second differences at the start (multires.h's
    // diagonalScales); maxScale caps the scales. 0: off.
    double diagonalMaxScale = 0;
    PreconditionerConfig preconditioner;  // SPSA only
    bool fixMeanHeight = false;           // MeanPreservingParametrization (multires.h)

    int iterations() const {
        return method == OptimizerMethod::Spsa ? spsa.iterations : annealing.iterations;
    }
    std::uint32_t seed() const {
        return method == OptimizerMethod::Spsa ? spsa.seed : annealing.seed;
    }
};

// Reads the scene's "optimizer" object (docs/design.md); absent keys keep their defaults.
// Raises InputError naming `path` and /optimizer/<key>.
DesignConfig parseDesignConfig(const nlohmann::json& sceneJson, const std::string& path);
// The settings as written to summary.json and to the design folder's scene.json; NaN gains
// (to be calibrated) are written as null.
nlohmann::json designConfigToJson(const DesignConfig& c);

struct DesignOutcome {
    OptimizerResult result;
    BSplineSurface best;     // the best surface found
    Image target;            // the target as the objective used it, W/mm^2
    double targetFluxW = 0;  // its total flux: what the starting surface sends onto the receiver
    double initialMse = 0;
    nlohmann::json calibration;           // what calibration found (and whether values were given)
    std::vector<ProgressRecord> records;  // every progress record, in order
    std::vector<double> scales;           // the diagonal scaling used, if any
};

// relativeTarget: the scene's target at the receiver resolution (target_io's loadTarget).
// The callbacks' progress is called after the outcome's records are appended.
DesignOutcome runDesign(const Scene& scene, const BSplineSurface& initial,
                        const Image& relativeTarget, Renderer& renderer, const DesignConfig& config,
                        const OptimizerCallbacks& callbacks);

}  // namespace caustic
