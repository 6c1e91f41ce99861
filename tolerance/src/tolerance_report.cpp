#include "caustic/tolerance_report.h"

#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "caustic/base/error.h"
#include "caustic/base/file_util.h"
#include "caustic/base/python_runner.h"
#include "caustic/image_io.h"
#include "caustic/scene/scene_io.h"

namespace caustic {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string number(double v) {
    if (std::isnan(v)) return "nan";
    if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
    char buf[64];
    const auto r = std::to_chars(buf, buf + sizeof buf, v);
    return std::string(buf, r.ptr);
}

// "0.02" -> "p0.02": a file-name-safe label for a precision.
std::string precisionLabel(double p) {
    return "p" + number(p);
}

json metricValuesJson(const MetricValues& v) {
    json j = json::object();
    for (int m = 0; m < kMetricCount; ++m) j[metricInfo(m).key] = v[m];  // NaN, inf -> null
    return j;
}

json summaryJson(const MetricSummary& s, int trialOfWorst) {
    return {{"count", s.count},
            {"mean", s.mean},
            {"std", s.std},
            {"min", s.min},
            {"max", s.max},
            {"p50", s.p50},
            {"p90", s.p90},
            {"p95", s.p95},
            {"p99", s.p99},
            {"worst", s.worst},
            {"worst_trial", trialOfWorst}};
}

json precisionJson(const PrecisionResult& pr, const std::vector<Spec>& specs) {
    json j;
    j["precision_mm"] = pr.precisionMm;
    j["trials"] = pr.trials.size();
    json sum = json::object();
    for (int m = 0; m < kMetricCount; ++m) {
        const MetricSummary& s = pr.summaries[m];
        sum[metricInfo(m).key] =
            summaryJson(s, s.worstIndex >= 0 ? pr.trials[s.worstIndex].trial : -1);
    }
    j["summary"] = sum;
    json y = json::array();
    const int n = static_cast<int>(pr.trials.size());
    for (std::size_t s = 0; s < pr.passes.size(); ++s) {
        y.push_back({{"spec", s < specs.size() ? specs[s].text : std::string("all")},
                     {"passes", pr.passes[s]},
                     {"trials", n},
                     {"yield", n > 0 ? double(pr.passes[s]) / n : 0.0},
                     {"wilson95", {pr.yields[s].lo, pr.yields[s].hi}}});
    }
    j["yield"] = y;
    return j;
}

// The 99.9th percentile of an image (its brightest pixels clip, as in writeViewablePng).
double viewWhite(const Image& img) {
    std::vector<double> v(img.pixels);
    if (v.empty()) return 1.0;
    const std::size_t k = std::min(v.size() - 1, std::size_t(0.999 * double(v.size())));
    std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(k), v.end());
    return v[k] > 0 ? v[k] : 1.0;
}

const char* samplerName(Sampler s) {
    return s == Sampler::Hammersley ? "hammersley" : s == Sampler::Random ? "random" : "jittered";
}

// A .npy file (NumPy format 1.0): little-endian float64, C order.
void writeNpy(const std::string& path, const std::vector<double>& v, int rows, int cols) {
    std::string header = "{'descr': '<f8', 'fortran_order': False, 'shape': (" +
                         std::to_string(rows) + ", " + std::to_string(cols) + "), }";
    const std::size_t total = 10 + header.size() + 1;
    header.append((64 - total % 64) % 64, ' ');
    header += '\n';
    std::string out = "\x93NUMPY";
    out += '\x01';
    out += '\x00';
    const std::uint16_t len = static_cast<std::uint16_t>(header.size());
    out += static_cast<char>(len & 0xFF);
    out += static_cast<char>(len >> 8);
    out += header;
    static_assert(sizeof(double) == 8);
    const std::size_t at = out.size();
    out.resize(at + v.size() * 8);
    std::memcpy(out.data() + at, v.data(), v.size() * 8);  // x86-64 and aarch64: little-endian
    writeFileAtomic(path, out);
}

}  // namespace

std::string toleranceReportScript() {
    return (fs::path(projectDataDir()) / "tolerance" / "report" / "make_report.py").string();
}

nlohmann::json robustDesignRecord(const DesignFolder& d) {
    if (d.summary.is_object() && d.summary.contains("robust") && d.summary["robust"].is_object())
        return d.summary["robust"];
    return nullptr;
}

namespace {

// The comparison's numbers: per precision, both designs' nominal values and trial means of
// the main metrics, and the yields of every spec.
json comparisonJson(const ToleranceResult& r, const DesignFolder& d, const ToleranceComparison& c) {
    const ToleranceResult& o = *c.result;
    const int keys[] = {int(Metric::RelRmsNominal), int(Metric::RelRmsTarget),
                        int(Metric::SsimTarget), int(Metric::Efficiency)};
    auto side = [&](const ToleranceResult& res, const Study& st, const DesignFolder& df) {
        json nominal, mean;
        for (int m : keys) {
            nominal[metricInfo(m).key] = res.nominalValues[m];
            mean[metricInfo(m).key] = st.summaries[m].mean;
        }
        json yields = json::array();
        for (std::size_t k = 0; k < st.passes.size(); ++k)
            yields.push_back(
                {{"spec", k < res.specs.size() ? res.specs[k].text : std::string("all")},
                 {"passes", st.passes[k]},
                 {"trials", st.trials.size()}});
        return json{{"folder", df.folder},
                    {"robust_design", robustDesignRecord(df)},
                    {"nominal", nominal},
                    {"mean", mean},
                    {"yield", yields}};
    };
    json studies = json::array();
    for (std::size_t i = 0; i < r.studies.size(); ++i)
        studies.push_back({{"precision_mm", r.studies[i].precisionMm},
                           {"this", side(r, r.studies[i], d)},
                           {"other", side(o, o.studies[i], *c.design)}});
    return {{"other_design", c.design->folder},
            {"same_options", "the other design was studied with this report's options and seed"},
            {"studies", studies}};
}

}  // namespace

std::string toleranceReportJson(const ToleranceResult& r, const DesignFolder& d,
                                const ToleranceComparison& comparison) {
    const Scene& sc = d.loaded.scene;
    const SurfaceGrid& g = d.surface.grid();
    const ToleranceOptions& o = r.options;
    json j;
    j["format"] = "caustic tolerance report";
    j["version"] = 1;
    j["design"] = {{"folder", d.folder}, {"scene", d.scenePath}, {"summary", d.summary}};
    j["robust_design"] = robustDesignRecord(d);
    json light;
    if (sc.light.type == LightType::Point)
        light = {
            {"type", "point"},
            {"position_mm", {sc.light.positionMm.x, sc.light.positionMm.y, sc.light.positionMm.z}},
            {"intensity_w_per_sr", sc.light.intensityWPerSr}};
    else
        light = {{"type", "directional"},
                 {"direction", {sc.light.direction.x, sc.light.direction.y, sc.light.direction.z}},
                 {"irradiance_w_per_mm2", sc.light.irradianceWPerMm2}};
    json material = sc.material.type == MaterialType::Reflective
                        ? json{{"type", "reflective"}, {"reflectance", sc.material.reflectance}}
                        : json{{"type", "refractive"},
                               {"ior", sc.material.ior},
                               {"ior_outside", sc.material.iorOutside}};
    const Receiver& rc = sc.receiver;
    j["scene"] = {{"name", d.loaded.raw.value("name", "")},
                  {"control_points", {g.nx, g.ny}},
                  {"patches", g.patchCount()},
                  {"pitch_mm", {g.hxMm, g.hyMm}},
                  {"aperture_mm",
                   {{"x", {d.surface.aperture().x0Mm, d.surface.aperture().x1Mm}},
                    {"y", {d.surface.aperture().y0Mm, d.surface.aperture().y1Mm}}}},
                  {"light", light},
                  {"material", material},
                  {"receiver",
                   {{"z_mm", rc.oriented ? json(nullptr) : json(rc.zMm)},
                    {"x_mm", {rc.x0Mm, rc.x1Mm}},
                    {"y_mm", {rc.y0Mm, rc.y1Mm}},
                    {"resolution", {rc.width, rc.height}},
                    {"pixel_mm", {rc.pixelWidthMm(), rc.pixelHeightMm()}}}}};
    if (rc.oriented) {
        // x_mm and y_mm are then the ranges along the plane's u and v axes.
        const ReceiverAxes ax = rc.axes();
        j["scene"]["receiver"]["origin_mm"] = {ax.originMm.x, ax.originMm.y, ax.originMm.z};
        j["scene"]["receiver"]["normal"] = {ax.normal.x, ax.normal.y, ax.normal.z};
        j["scene"]["receiver"]["u"] = {ax.u.x, ax.u.y, ax.u.z};
    }
    j["render"] = {{"backend", r.backend},
                   {"samples_per_patch", r.samplesPerPatch},
                   {"design_samples_per_patch", sc.render.samplesPerPatch},
                   {"samples_per_render", std::int64_t(g.patchCount()) * r.samplesPerPatch},
                   {"sampler", samplerName(sc.render.sampler)},
                   {"splat", sc.render.splat == SplatKind::Nearest ? "nearest" : "bilinear"},
                   {"common_random_numbers", true}};
    json model = {{"type", errorModelName(o.model.kind)},
                  {"on", "control point heights"},
                  {"precision_means", o.model.kind == ErrorModelKind::Uniform
                                          ? "half-width: errors uniform on [-p, p)"
                                          : "standard deviation of each control height's error"}};
    if (o.model.kind == ErrorModelKind::Correlated) {
        model["correlation_length_mm"] = o.model.correlationLengthMm;
        model["correlation"] = "exp(-r^2 / l^2)";
    }
    j["model"] = model;
    j["seed"] = o.seed;
    j["trials"] = o.trials;
    json specs = json::array();
    for (const Spec& s : r.specs) specs.push_back(s.text);
    j["specs"] = specs;
    j["primary_metric"] = metricInfo(r.primaryMetric).key;
    json metrics = json::array();
    for (int m = 0; m < kMetricCount; ++m) {
        const MetricInfo& mi = metricInfo(m);
        metrics.push_back({{"key", mi.key},
                           {"label", mi.label},
                           {"unit", mi.unit},
                           {"better", mi.better == Better::Lower    ? "lower"
                                      : mi.better == Better::Higher ? "higher"
                                                                    : "neither"}});
    }
    j["metrics"] = metrics;
    int supportPixels = 0;
    for (unsigned char s : r.support) supportPixels += s;
    j["nominal"] = metricValuesJson(r.nominalValues);
    j["noise_floor"] = o.noiseFloorRenders > 0 ? metricValuesJson(r.noiseFloor) : json(nullptr);
    j["noise_floor_renders"] = o.noiseFloorRenders;
    j["flux"] = {{"source_w", r.sourceFluxW},
                 {"target_w", r.targetFluxW},
                 {"nominal_on_receiver_w", r.nominalValues[int(Metric::ReceiverFlux)]}};
    j["support"] = {{"fraction_of_target_peak", o.supportFraction}, {"pixels", supportPixels}};
    j["metric_blur_px"] = o.metricBlurPx;

    json studies = json::array();
    for (const Study& st : r.studies) {
        json s = precisionJson(st, r.specs);
        const std::string label = precisionLabel(st.precisionMm);
        s["label"] = label;
        s["typical_trial"] = st.trials[st.typicalTrial].trial;
        s["worst_trial"] = st.trials[st.worstTrial].trial;
        s["typical"] = metricValuesJson(st.trials[st.typicalTrial].values);
        s["worst"] = metricValuesJson(st.trials[st.worstTrial].values);
        s["files"] = {{"typical_image", "images/" + label + "_typical.exr"},
                      {"worst_image", "images/" + label + "_worst.exr"},
                      {"typical_surface", "surfaces/" + label + "_typical.json"},
                      {"worst_surface", "surfaces/" + label + "_worst.json"}};
        const SensitivityMap& m = st.sensitivity;
        if (m.regionsX > 0)
            s["sensitivity"] = {{"regions", {m.regionsX, m.regionsY}},
                                {"trials_per_region", o.sensitivityTrials},
                                {"control_edges_x", m.controlEdgesX},
                                {"control_edges_y", m.controlEdgesY},
                                {"x_edges_mm", m.xEdgesMm},
                                {"y_edges_mm", m.yEdgesMm},
                                {"mse_nominal", m.mseNominal},
                                {"relrms_nominal", m.relRmsNominal},
                                {"rss_relrms_nominal", m.rssRelRmsNominal}};
        else
            s["sensitivity"] = nullptr;
        studies.push_back(s);
    }
    j["studies"] = studies;
    json sweep = json::array();
    for (const PrecisionResult& pr : r.sweep) sweep.push_back(precisionJson(pr, r.specs));
    j["sweep"] = sweep;
    j["yield_goal"] = o.yieldGoal;
    j["required_precision_mm"] =
        r.requiredPrecisionMm >= 0 ? json(r.requiredPrecisionMm) : json(nullptr);
    j["comparison"] = comparison.result ? comparisonJson(r, d, comparison) : json(nullptr);
    j["files"] = {{"nominal_image", "images/nominal.exr"},
                  {"target_image", "images/target.exr"},
                  {"trials", "trials.csv"},
                  {"page", "report.html"}};
    return j.dump(2) + "\n";
}

std::string toleranceTrialsCsv(const ToleranceResult& r) {
    std::string out = "set,precision_mm,trial";
    for (int m = 0; m < kMetricCount; ++m) out += std::string(",") + metricInfo(m).key;
    out += "\n";
    auto rows = [&](const char* set, const PrecisionResult& pr) {
        for (const TrialRecord& t : pr.trials) {
            out += set;
            out += "," + number(pr.precisionMm) + "," + std::to_string(t.trial);
            for (int m = 0; m < kMetricCount; ++m) out += "," + number(t.values[m]);
            out += "\n";
        }
    };
    for (const Study& s : r.studies) rows("study", s);
    for (const PrecisionResult& p : r.sweep) rows("sweep", p);
    return out;
}

void writeToleranceReport(const ToleranceResult& r, const DesignFolder& d,
                          const std::string& folder, const ToleranceComparison& comparison) {
    const fs::path dir(folder);
    ensureDirectory(folder);
    ensureDirectory((dir / "images").string());
    ensureDirectory((dir / "surfaces").string());
    const std::string jsonPath = (dir / "report.json").string();
    const std::string csvPath = (dir / "trials.csv").string();
    writeFileAtomic(jsonPath, toleranceReportJson(r, d, comparison));
    writeFileAtomic(csvPath, toleranceTrialsCsv(r));

    const Aperture& ap = d.surface.aperture();
    const int nx = d.surface.nx(), ny = d.surface.ny();
    // Linear EXR, and PNG views all on the nominal's white level, so that they compare.
    const double white = viewWhite(r.nominal);
    auto image = [&](const std::string& name, const Image& img) {
        if (!imageIoAvailable()) return;
        writeExr((dir / "images" / (name + ".exr")).string(), img);
        writeViewablePng((dir / "images" / (name + ".png")).string(), img, white);
    };
    image("nominal", r.nominal);
    image("target", r.target);
    for (const Study& st : r.studies) {
        const std::string label = precisionLabel(st.precisionMm);
        image(label + "_typical", st.typical);
        image(label + "_worst", st.worst);
        saveSurface(Surface(ap, nx, ny, st.typicalHeightsMm),
                    (dir / "surfaces" / (label + "_typical.json")).string());
        saveSurface(Surface(ap, nx, ny, st.worstHeightsMm),
                    (dir / "surfaces" / (label + "_worst.json")).string());
    }

    // The arrays the page's script plots, in a private temporary folder.
    std::string tmpl = (fs::temp_directory_path() / "caustic-tolerance-XXXXXX").string();
    if (!::mkdtemp(tmpl.data())) throw InputError(tmpl, "", "cannot create a temporary folder");
    const fs::path arrays(tmpl);
    struct Cleanup {
        fs::path p;
        ~Cleanup() {
            std::error_code ec;
            fs::remove_all(p, ec);
        }
    } cleanup{arrays};
    const int w = r.nominal.width, h = r.nominal.height;
    writeNpy((arrays / "nominal.npy").string(), r.nominal.pixels, h, w);
    writeNpy((arrays / "target.npy").string(), r.target.pixels, h, w);
    writeNpy((arrays / "support.npy").string(),
             std::vector<double>(r.support.begin(), r.support.end()), h, w);
    for (std::size_t s = 0; s < r.studies.size(); ++s) {
        const std::string k = "study" + std::to_string(s);
        writeNpy((arrays / (k + "_typical.npy")).string(), r.studies[s].typical.pixels, h, w);
        writeNpy((arrays / (k + "_worst.npy")).string(), r.studies[s].worst.pixels, h, w);
    }
    const std::string script = toleranceReportScript();
    writeViaTemporary((dir / "report.html").string(), [&](const std::string& tmp) {
        const PythonResult pr = runPython(script, {"--report", jsonPath, "--trials", csvPath,
                                                   "--arrays", arrays.string(), "--out", tmp});
        if (pr.exitCode != 0) {
            std::string tail = pr.output;
            if (tail.size() > 2000) tail = "..." + tail.substr(tail.size() - 2000);
            throw std::runtime_error("report.html: " + script + " failed (exit code " +
                                     std::to_string(pr.exitCode) + "):\n" + tail);
        }
    });
}

}  // namespace caustic
