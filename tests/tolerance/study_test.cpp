// The Monte Carlo study on synthetic designs, through the CPU renderer.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "caustic/base/error.h"
#include "caustic/render/cpu_renderer.h"
#include "caustic/scene/scene_io.h"
#include "caustic/tolerance_report.h"
#include "caustic/tolerance_study.h"
#include "design_fixture.h"

namespace caustic {
namespace {

using nlohmann::json;

ToleranceOptions quickOptions() {
    ToleranceOptions o;
    o.trials = 24;
    o.sweepMm = {};
    o.sweepTrials = 0;
    o.sensitivityRegions = 0;
    return o;
}

// As `caustic tolerance` does: twice the design's samples per patch.
ToleranceResult run(const DesignFolder& d, ToleranceOptions o, int threads = 0) {
    Scene s = d.loaded.scene;
    s.render.samplesPerPatch *= 2;
    CpuRenderer r(s, d.surface.grid(), RenderSettings::fromScene(s.render), threads);
    o.threads = threads;
    return runToleranceStudy(r, d, o);
}

bool sameBits(double a, double b) {
    return std::memcmp(&a, &b, sizeof a) == 0;
}

TEST(ToleranceReport, SaysARobustDesignIsOneAndComparesItWithTheOtherDesign) {
    DesignFolder robust = test::makeDesign(test::smallMirrorScene(), 0.1);
    const json record = {{"model", {{"type", "uniform"}}},
                         {"precision_mm", 0.02},
                         {"perturbations", 8},
                         {"seed", 0}};
    robust.summary = {{"robust", record}};
    const DesignFolder nominal = test::makeDesign(test::smallMirrorScene(), 0.3);
    ToleranceOptions o = quickOptions();
    o.precisionsMm = {0.01, 0.05};
    const ToleranceResult r = run(robust, o), n = run(nominal, o);
    const json alone = json::parse(toleranceReportJson(r, robust));
    EXPECT_EQ(alone["robust_design"], record);
    EXPECT_TRUE(alone["comparison"].is_null());
    EXPECT_TRUE(json::parse(toleranceReportJson(n, nominal))["robust_design"].is_null());
    const json both = json::parse(toleranceReportJson(r, robust, {&nominal, &n}));
    const json& c = both["comparison"];
    ASSERT_EQ(c["studies"].size(), 2u);
    for (std::size_t k = 0; k < 2; ++k) {
        const json& st = c["studies"][k];
        EXPECT_EQ(st["precision_mm"], o.precisionsMm[k]);
        EXPECT_EQ(st["this"]["robust_design"], record);
        EXPECT_TRUE(st["other"]["robust_design"].is_null());
        for (Metric m : {Metric::RelRmsNominal, Metric::RelRmsTarget, Metric::SsimTarget}) {
            const char* key = metricInfo(int(m)).key;
            EXPECT_EQ(st["this"]["mean"][key].get<double>(), r.studies[k].summaries[int(m)].mean);
            EXPECT_EQ(st["other"]["mean"][key].get<double>(), n.studies[k].summaries[int(m)].mean);
            EXPECT_EQ(st["other"]["nominal"][key].get<double>(), n.nominalValues[int(m)]);
        }
        EXPECT_EQ(st["other"]["yield"][0]["passes"], n.studies[k].passes[0]);
        // Two different designs: the comparison is not of a design with itself.
        EXPECT_NE(st["this"]["mean"]["relrms_target"], st["other"]["mean"]["relrms_target"]);
    }
}

TEST(Tolerance, ZeroPrecisionReproducesTheNominalMetricsExactly) {
    const DesignFolder d = test::makeDesign(test::smallMirrorScene());
    for (ErrorModelKind kind :
         {ErrorModelKind::Uniform, ErrorModelKind::Gaussian, ErrorModelKind::Correlated}) {
        ToleranceOptions o = quickOptions();
        o.model.kind = kind;
        o.precisionsMm = {0.0};
        o.trials = 5;
        const ToleranceResult r = run(d, o);
        ASSERT_EQ(r.studies.size(), 1u);
        for (const TrialRecord& t : r.studies[0].trials)
            for (int m = 0; m < kMetricCount; ++m)
                EXPECT_TRUE(sameBits(t.values[m], r.nominalValues[m]))
                    << errorModelName(kind) << " trial " << t.trial << " " << metricInfo(m).key
                    << ": " << t.values[m] << " vs nominal " << r.nominalValues[m];
        EXPECT_EQ(r.nominalValues[int(Metric::MseNominal)], 0.0);
        EXPECT_NEAR(r.nominalValues[int(Metric::SsimNominal)], 1.0, 1e-14);
        // The nominal is compared with a real target: not trivially zero.
        EXPECT_GT(r.nominalValues[int(Metric::MseTarget)], 0.0);
        EXPECT_EQ(r.studies[0].passes.back(), 5);
    }
}

// Below the precision at which the perturbed patches start to focus before the receiver
// (about 0.05 mm here), every degradation metric grows with the precision.
TEST(Tolerance, DegradationGrowsWithPrecision) {
    const DesignFolder d = test::makeDesign(test::smallMirrorScene());
    for (ErrorModelKind kind :
         {ErrorModelKind::Uniform, ErrorModelKind::Gaussian, ErrorModelKind::Correlated}) {
        ToleranceOptions o = quickOptions();
        o.model = {kind, 15.0};
        o.precisionsMm = {0.002, 0.006, 0.018};
        const ToleranceResult r = run(d, o);
        for (std::size_t k = 1; k < r.studies.size(); ++k) {
            const auto& a = r.studies[k - 1].summaries;
            const auto& b = r.studies[k].summaries;
            const char* name = errorModelName(kind);
            EXPECT_GT(b[int(Metric::RelRmsNominal)].mean, a[int(Metric::RelRmsNominal)].mean)
                << name;
            EXPECT_GT(b[int(Metric::RelRmsTarget)].mean, a[int(Metric::RelRmsTarget)].mean) << name;
            EXPECT_LT(b[int(Metric::SsimNominal)].mean, a[int(Metric::SsimNominal)].mean) << name;
            EXPECT_GT(b[int(Metric::CentroidShiftNominal)].mean,
                      a[int(Metric::CentroidShiftNominal)].mean)
                << name;
            EXPECT_GT(b[int(Metric::SurfaceRmsError)].mean, a[int(Metric::SurfaceRmsError)].mean)
                << name;
        }
        // Small errors: degradation about proportional to the precision (tripled each step).
        const double r0 = r.studies[0].summaries[int(Metric::RelRmsNominal)].mean;
        const double r1 = r.studies[1].summaries[int(Metric::RelRmsNominal)].mean;
        EXPECT_GT(r1 / r0, 2.0) << errorModelName(kind);
        EXPECT_LT(r1 / r0, 4.0) << errorModelName(kind);
    }
}

TEST(Tolerance, MeshAndFacetDesignsDegradeWithPrecisionToo) {
    // The study on the other surfaces (surface.h): a mesh's vertices and a facet grid's planes
    // (each following the error field at its corners) take the errors; at zero precision the
    // nominal comes back exactly, and the caustic and the surface error grow with the precision.
    for (const char* kind : {"mesh", "facets"}) {
        json scene = test::smallMirrorScene();
        scene["surface"].erase("control_points");
        scene["surface"]["type"] = kind;
        scene["surface"][std::string(kind) == "mesh" ? "vertices" : "facets"] = {16, 16};
        const DesignFolder d = test::makeDesign(scene);
        ASSERT_EQ(d.surface.kind(),
                  std::string(kind) == "mesh" ? SurfaceKind::Mesh : SurfaceKind::Facets);
        for (ErrorModelKind model : {ErrorModelKind::Gaussian, ErrorModelKind::Correlated}) {
            ToleranceOptions o = quickOptions();
            o.model = {model, 15.0};
            o.precisionsMm = {0.0, 0.002, 0.006};
            o.trials = 12;
            const ToleranceResult r = run(d, o);
            ASSERT_EQ(r.studies.size(), 3u);
            for (const TrialRecord& t : r.studies[0].trials)
                EXPECT_TRUE(sameBits(t.values[int(Metric::MseNominal)], 0.0)) << kind;
            const auto& a = r.studies[1].summaries;
            const auto& b = r.studies[2].summaries;
            EXPECT_GT(a[int(Metric::RelRmsNominal)].mean, 0.0) << kind;
            EXPECT_GT(b[int(Metric::RelRmsNominal)].mean, a[int(Metric::RelRmsNominal)].mean)
                << kind;
            EXPECT_GT(b[int(Metric::SurfaceRmsError)].mean, a[int(Metric::SurfaceRmsError)].mean)
                << kind;
            // The surface error is the precision's order: the field's RMS on the surface.
            EXPECT_GT(a[int(Metric::SurfaceRmsError)].mean, 0.2 * 0.002) << kind;
            EXPECT_LT(a[int(Metric::SurfaceRmsError)].mean, 3 * 0.002) << kind;
        }
    }
}

TEST(Tolerance, SameSeedSameNumbersWhateverTheThreads) {
    const DesignFolder d = test::makeDesign(test::smallMirrorScene());
    ToleranceOptions o = quickOptions();
    o.precisionsMm = {0.01};
    o.sweepMm = {0.005, 0.02};
    o.sweepTrials = 6;
    o.sensitivityRegions = 3;
    o.sensitivityTrials = 1;
    const ToleranceResult a = run(d, o, 1), b = run(d, o, 2);
    o.seed = 1;
    const ToleranceResult c = run(d, o, 2);
    ASSERT_EQ(a.studies[0].trials.size(), b.studies[0].trials.size());
    bool differs = false;
    for (std::size_t t = 0; t < a.studies[0].trials.size(); ++t)
        for (int m = 0; m < kMetricCount; ++m) {
            EXPECT_TRUE(
                sameBits(a.studies[0].trials[t].values[m], b.studies[0].trials[t].values[m]));
            differs = differs ||
                      !sameBits(a.studies[0].trials[t].values[m], c.studies[0].trials[t].values[m]);
        }
    EXPECT_TRUE(differs) << "another seed must give other trials";
    EXPECT_EQ(a.studies[0].sensitivity.mseNominal, b.studies[0].sensitivity.mseNominal);
    EXPECT_EQ(a.studies[0].typical.pixels, b.studies[0].typical.pixels);
    ASSERT_EQ(a.sweep.size(), 2u);
    for (std::size_t t = 0; t < a.sweep[1].trials.size(); ++t)
        EXPECT_TRUE(sameBits(a.sweep[1].trials[t].values[0], b.sweep[1].trials[t].values[0]));
}

// Common random numbers: trial t at two precisions uses one unit field, so the trials of the
// sweep at the study's precision are the study's own.
TEST(Tolerance, SweepAtTheStudysPrecisionRepeatsItsTrials) {
    const DesignFolder d = test::makeDesign(test::smallMirrorScene());
    ToleranceOptions o = quickOptions();
    o.trials = 4;
    o.precisionsMm = {0.01};
    o.sweepMm = {0.01};
    o.sweepTrials = 8;  // 4 taken from the study, 4 rendered for the sweep
    ToleranceOptions longer = o;
    longer.trials = 8;
    const ToleranceResult a = run(d, o), b = run(d, longer);
    ASSERT_EQ(a.sweep[0].trials.size(), 8u);
    for (int t = 0; t < 8; ++t)
        for (int m = 0; m < kMetricCount; ++m)
            EXPECT_TRUE(sameBits(a.sweep[0].trials[t].values[m], b.studies[0].trials[t].values[m]))
                << t << " " << metricInfo(m).key;
}

// A refracting plate under collimated light whose receiver sees only the light through the
// x < 0 half: errors on control points that shape only the x > 0 half never reach it.
TEST(Tolerance, SensitivityIsZeroWhereTheLightMissesTheReceiver) {
    const json scene = json::parse(R"({
      "version": 1,
      "light": {"type": "directional", "direction": [0, 0, -1], "irradiance": 0.01},
      "surface": {"type": "bspline", "aperture": {"x": [-50, 50], "y": [-50, 50]},
                  "control_points": [12, 12], "init": {"type": "plane", "z": 0}},
      "material": {"type": "refractive", "ior": 1.5},
      "receiver": {"z": -100, "x": [-55, 0], "y": [-60, 60], "resolution": [22, 48]},
      "render": {"samples_per_patch": 256}
    })");
    const DesignFolder d = test::makeDesign(scene, 0.2);
    ToleranceOptions o = quickOptions();
    o.trials = 2;
    o.precisionsMm = {0.01};
    o.sensitivityRegions = 4;  // 3 control points per region along x
    o.sensitivityTrials = 2;
    const ToleranceResult r = run(d, o);
    const SensitivityMap& m = r.studies[0].sensitivity;
    ASSERT_EQ(m.regionsX, 4);
    ASSERT_EQ(m.regionsY, 4);
    const SurfaceGrid& g = d.surface.grid();
    for (int b = 0; b < m.regionsY; ++b)
        for (int a = 0; a < m.regionsX; ++a) {
            const double v = m.mseNominal[b * m.regionsX + a];
            // Control point i shapes the spans i-3..i, x in [x0 + (i-3) h, x0 + (i+1) h].
            const double firstSpanXMm = g.x0Mm + (m.controlEdgesX[a] - 3) * g.hxMm;
            const double lastSpanXMm = g.x0Mm + m.controlEdgesX[a + 1] * g.hxMm;
            if (firstSpanXMm > 5.0) {
                EXPECT_EQ(v, 0.0) << "region " << a << "," << b;
            }
            if (lastSpanXMm < -5.0) {
                EXPECT_GT(v, 0.0) << "region " << a << "," << b;
            }
        }
}

// The noise floor is sampling noise: other sample sets of the same surface differ from the
// nominal's, by about 1/sqrt(samples).
TEST(Tolerance, NoiseFloorShrinksWithTheSampleCount) {
    const DesignFolder d = test::makeDesign(test::smallMirrorScene());
    ToleranceOptions o = quickOptions();
    o.trials = 1;
    o.precisionsMm = {0.0};
    o.metricBlurPx = 0;
    double floor[2];
    for (int k = 0; k < 2; ++k) {
        Scene s = d.loaded.scene;
        s.render.samplesPerPatch = k == 0 ? 256 : 4096;
        CpuRenderer r(s, d.surface.grid(), RenderSettings::fromScene(s.render));
        const ToleranceResult res = runToleranceStudy(r, d, o);
        floor[k] = res.noiseFloor[int(Metric::RelRmsNominal)];
        EXPECT_GT(floor[k], 0.0);
        EXPECT_EQ(res.studies[0].summaries[int(Metric::RelRmsNominal)].max, 0.0);
    }
    // 16 times the samples: about a quarter of the noise (stratified samples do better).
    EXPECT_LT(floor[1], 0.4 * floor[0]);
}

TEST(Tolerance, SceneSectionSetsOptionsAndRejectsUnknownKeys) {
    json scene = test::smallMirrorScene();
    scene["tolerance"] = json::parse(R"({"precision_mm": [0.01, 0.1], "model": "correlated",
        "correlation_length_mm": 7, "trials": 50, "spec": ["ssim_target>=0.9", "relrms<=20%"],
        "sweep_mm": [0.01], "metric_blur_px": 0})");
    ToleranceOptions o;
    readToleranceSection(scene, "scene.json", &o);
    EXPECT_EQ(o.precisionsMm, (std::vector<double>{0.01, 0.1}));
    EXPECT_EQ(o.model.kind, ErrorModelKind::Correlated);
    EXPECT_EQ(o.model.correlationLengthMm, 7.0);
    EXPECT_EQ(o.trials, 50);
    ASSERT_EQ(o.specs.size(), 2u);
    EXPECT_EQ(o.specs[1].text, "relrms_nominal<=0.2");
    EXPECT_EQ(o.metricBlurPx, 0.0);
    scene["tolerance"]["precison_mm"] = 0.1;
    try {
        readToleranceSection(scene, "scene.json", &o);
        FAIL() << "an unknown key must be rejected";
    } catch (const InputError& e) {
        EXPECT_EQ(e.pointer(), "/tolerance/precison_mm");
    }
}

SurfaceGrid test16Grid() {
    SurfaceGrid g;
    g.nx = g.ny = 16;
    return g;
}

TEST(Tolerance, ListsAndRenderCountAreBoundedNamingTheKeyAndTheLimit) {
    const json base = test::smallMirrorScene();
    auto pointerOf = [&](const char* key, const json& value, std::string* what) {
        json scene = base;
        scene["tolerance"][key] = value;
        ToleranceOptions o;
        try {
            readToleranceSection(scene, "scene.json", &o);
            checkStudyBounds(o, test16Grid(), "scene.json");
        } catch (const InputError& e) {
            *what = e.expected();
            return e.pointer();
        }
        return std::string();
    };
    std::string what;
    EXPECT_EQ(pointerOf("precision_mm", std::vector<double>(17, 0.01), &what),
              "/tolerance/precision_mm");
    EXPECT_NE(what.find("at most 16 precisions"), std::string::npos) << what;
    EXPECT_EQ(pointerOf("precision_mm", std::vector<double>(16, 0.01), &what), "");
    EXPECT_EQ(pointerOf("sweep_mm", std::vector<double>(33, 0.01), &what), "/tolerance/sweep_mm");
    EXPECT_NE(what.find("at most 32"), std::string::npos) << what;
    EXPECT_EQ(pointerOf("spec", std::vector<std::string>(17, "relrms<=0.1"), &what),
              "/tolerance/spec");
    // 10^6 trials at each of 16 precisions: 1.6e7 renders, over the 10^7 limit.
    json scene = base;
    scene["tolerance"] = {{"trials", 1000000}, {"precision_mm", std::vector<double>(16, 0.01)}};
    ToleranceOptions o;
    readToleranceSection(scene, "scene.json", &o);
    const SurfaceGrid grid = test16Grid();
    EXPECT_GT(studyRenderCount(o, grid), kMaxStudyRenders);
    try {
        checkStudyBounds(o, grid, "scene.json");
        FAIL() << "a study of 1.6e7 renders must be refused";
    } catch (const InputError& e) {
        EXPECT_EQ(e.pointer(), "/tolerance");
        EXPECT_NE(e.expected().find("at most 10000000 renders"), std::string::npos) << e.what();
    }
}

}  // namespace
}  // namespace caustic
