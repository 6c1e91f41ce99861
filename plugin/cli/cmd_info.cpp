// caustic info SCENE [--surface FILE] [--json]: what the scene models and its derived numbers.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "caustic/render/cpu_renderer.h"
#include "caustic/scene/flux.h"
#include "caustic/target_io.h"
#include "cli_common.h"
#include "commands.h"

namespace caustic::cli {

namespace {

std::string formatNumber(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", v);
    return buf;
}

struct InfoArgs {
    std::string scene, surface;
    bool json = false;
    RenderFlags flags;
};

const char* lightName(LightType t) {
    return t == LightType::Point ? "point" : "directional";
}

void runInfo(const InfoArgs& a) {
    const SceneAndSurface in = loadSceneAndSurface(a.scene, a.surface);
    Scene scene;
    const RenderSettings settings = applyRenderFlags(in.loaded.scene, a.flags, &scene);
    const Surface& s = in.surface;
    const SurfaceGrid& g = s.grid();
    const auto renderer = makeRenderer(scene, g, settings, a.flags);
    Image img(scene.receiver.width, scene.receiver.height);
    renderer->render(s.heightsMm().data(), 1, img.pixels.data());
    const double receivedW = img.sum() * scene.receiver.pixelAreaMm2();
    // The flux through the aperture is a CPU-side estimate whatever renders the image.
    const double incidentW =
        CpuRenderer(scene, g, settings, a.flags.threads).incidentFluxW(s.heightsMm().data());
    const auto& h = s.heightsMm();
    const auto [lo, hi] = std::minmax_element(h.begin(), h.end());
    const bool flat = *lo == *hi;
    LoadedTarget target;
    if (scene.target.present) target = loadTarget(scene);  // reports unreadable targets

    nlohmann::json j;
    j["scene"] = a.scene;
    j["light"] = {{"type", lightName(scene.light.type)}};
    if (scene.light.type == LightType::Point) {
        j["light"]["position_mm"] = {scene.light.positionMm.x, scene.light.positionMm.y,
                                     scene.light.positionMm.z};
        j["light"]["intensity_w_per_sr"] = scene.light.intensityWPerSr;
    } else {
        j["light"]["direction"] = {scene.light.direction.x, scene.light.direction.y,
                                   scene.light.direction.z};
        j["light"]["irradiance_w_per_mm2"] = scene.light.irradianceWPerMm2;
    }
    if (scene.material.type == MaterialType::Refractive)
        j["material"] = {{"type", "refractive"},
                         {"ior", scene.material.ior},
                         {"ior_outside", scene.material.iorOutside}};
    else
        j["material"] = {{"type", "reflective"}, {"reflectance", scene.material.reflectance}};
    j["surface"] = {{"type", surfaceKindName(g.kind)},
                    {gridKeyName(g.kind), {g.nx, g.ny}},
                    {"parameters", g.parameterCount()},
                    {"patches", g.patchCount()},
                    {"pitch_mm", {g.hxMm, g.hyMm}},
                    {"aperture_mm",
                     {{"x", {s.aperture().x0Mm, s.aperture().x1Mm}},
                      {"y", {s.aperture().y0Mm, s.aperture().y1Mm}}}},
                    {"height_range_mm", {*lo, *hi}}};
    if (g.kind == SurfaceKind::Mesh) j["surface"]["shading"] = shadingName(g.shading);
    const Receiver& rc = scene.receiver;
    const ReceiverAxes ax = rc.axes();
    auto vec = [](const Vec3d& v) { return nlohmann::json{v.x, v.y, v.z}; };
    j["receiver"] = {{"z_mm", rc.oriented ? nlohmann::json(nullptr) : nlohmann::json(rc.zMm)},
                     {"origin_mm", vec(ax.originMm)},
                     {"normal", vec(ax.normal)},
                     {"u", vec(ax.u)},
                     {"v", vec(ax.v)},
                     {"u_range_mm", {rc.x0Mm, rc.x1Mm}},
                     {"v_range_mm", {rc.y0Mm, rc.y1Mm}},
                     {"tilt_from_z_deg", std::acos(std::clamp(ax.normal.z, -1.0, 1.0)) * 180 / kPi},
                     {"resolution", {rc.width, rc.height}},
                     {"pixel_mm", {rc.pixelWidthMm(), rc.pixelHeightMm()}}};
    j["render"] = {{"samples_per_patch", settings.samplesPerPatch},
                   {"samples_per_evaluation", renderer->samplesPerEvaluation()},
                   {"backend", renderer->name()},
                   {"splat", settings.splat == SplatKind::Nearest ? "nearest" : "bilinear"},
                   {"sampler", settings.sampler.kind == Sampler::Hammersley ? "hammersley"
                               : settings.sampler.kind == Sampler::Random   ? "random"
                                                                            : "jittered"}};
    // What the physics includes: the paper's model, plus what the scene asks for (physics.h).
    const Material& m = scene.material;
    const bool point = scene.light.type == LightType::Point;
    j["modelled"] = {{"bounces", 1},
                     {"self_occlusion", false},
                     {"fresnel", m.fresnel},
                     {"absorption", m.absorptionPerMm > 0},
                     {"dispersion", !m.wavelengthsNm.empty()},
                     {"extended_source", point && scene.light.radiusMm > 0},
                     {"slab", m.type == MaterialType::Refractive && m.slab},
                     {"total_internal_reflection",
                      m.type == MaterialType::Refractive ? "drops the sample" : "n/a"}};
    if (m.absorptionPerMm > 0) j["modelled"]["absorption_per_mm"] = m.absorptionPerMm;
    if (!m.wavelengthsNm.empty()) {
        j["modelled"]["wavelengths_nm"] = m.wavelengthsNm;
        j["modelled"]["cauchy_b_um2"] = m.cauchyBUm2;
    }
    if (point && scene.light.radiusMm > 0) j["modelled"]["source_radius_mm"] = scene.light.radiusMm;
    if (m.type == MaterialType::Refractive && m.slab) {
        j["modelled"]["slab_bottom_z_mm"] = m.slabBottomZMm;
        j["modelled"]["slab_ior_below"] = m.iorBelow;
    }
    j["flux"] = {{"through_aperture_w", incidentW},
                 {"on_receiver_w", receivedW},
                 {"on_receiver_share", incidentW > 0 ? receivedW / incidentW : 0.0}};
    if (flat) j["flux"]["through_aperture_analytic_w"] = flatApertureFluxW(scene, *lo);
    j["target"] =
        scene.target.present
            ? nlohmann::json{{"image", scene.target.imagePath},
                             {"values", scene.target.irradiance ? "irradiance" : "relative"},
                             {"sample_format", target.sampleFormat},
                             {"encoding", imageEncodingName(target.encoding)},
                             {"encoding_from",
                              target.encodingFromScene ? "scene" : "sample format"},
                             {"blur_sigma_px", scene.target.blurSigmaPx},
                             {"resampled_to", {target.image.width, target.image.height}}}
            : nlohmann::json(nullptr);

    if (a.json) {
        std::printf("%s\n", j.dump(2).c_str());
        return;
    }
    std::printf("scene        %s\n", a.scene.c_str());
    if (scene.light.type == LightType::Point)
        std::printf("light        point at (%g, %g, %g) mm, %g W/sr\n", scene.light.positionMm.x,
                    scene.light.positionMm.y, scene.light.positionMm.z,
                    scene.light.intensityWPerSr);
    else
        std::printf("light        directional (%g, %g, %g), %g W/mm^2\n", scene.light.direction.x,
                    scene.light.direction.y, scene.light.direction.z,
                    scene.light.irradianceWPerMm2);
    if (scene.material.type == MaterialType::Refractive && scene.material.slab)
        std::printf(
            "material     refractive slab, ior %g (the glass), %g (light side), %g (below "
            "its bottom face)\n",
            scene.material.ior, scene.material.iorOutside, scene.material.iorBelow);
    else if (scene.material.type == MaterialType::Refractive)
        std::printf("material     refractive, ior %g (receiver side), %g (light side)\n",
                    scene.material.ior, scene.material.iorOutside);
    else
        std::printf("material     reflective, reflectance %g\n", scene.material.reflectance);
    std::printf("surface      %s, %d patches, pitch %g x %g mm\n", gridDescription(g).c_str(),
                g.patchCount(), g.hxMm, g.hyMm);
    std::printf("aperture     x [%g, %g] mm, y [%g, %g] mm; heights [%g, %g] mm\n",
                s.aperture().x0Mm, s.aperture().x1Mm, s.aperture().y0Mm, s.aperture().y1Mm, *lo,
                *hi);
    if (!rc.oriented) {
        std::printf("receiver     z = %g mm, %d x %d pixels of %g x %g mm\n", rc.zMm, rc.width,
                    rc.height, rc.pixelWidthMm(), rc.pixelHeightMm());
    } else {
        const Vec3d c = rc.centreMm();
        std::printf(
            "receiver     plane through (%g, %g, %g) mm, normal (%g, %g, %g) (%.4g deg "
            "from +z), u (%g, %g, %g), v (%g, %g, %g)\n",
            ax.originMm.x, ax.originMm.y, ax.originMm.z, ax.normal.x, ax.normal.y, ax.normal.z,
            j["receiver"]["tilt_from_z_deg"].get<double>(), ax.u.x, ax.u.y, ax.u.z, ax.v.x, ax.v.y,
            ax.v.z);
        std::printf(
            "             u [%g, %g] mm, v [%g, %g] mm (centre (%g, %g, %g) mm), %d x %d "
            "pixels of %g x %g mm\n",
            rc.x0Mm, rc.x1Mm, rc.y0Mm, rc.y1Mm, c.x, c.y, c.z, rc.width, rc.height,
            rc.pixelWidthMm(), rc.pixelHeightMm());
    }
    std::printf("render       %d samples per patch, %lld per evaluation, %s splat\n",
                settings.samplesPerPatch, static_cast<long long>(renderer->samplesPerEvaluation()),
                settings.splat == SplatKind::Nearest ? "nearest" : "bilinear");
    std::string modelled = "single bounce, no self-occlusion";
    modelled += m.fresnel
                    ? (m.type == MaterialType::Refractive
                           ? ", Fresnel transmission"
                           : ", Fresnel reflection of a dielectric of index " + formatNumber(m.ior))
                    : ", no Fresnel";
    modelled += m.absorptionPerMm > 0 ? ", absorption " + formatNumber(m.absorptionPerMm) + " /mm"
                                      : ", no absorption";
    if (!m.wavelengthsNm.empty()) {
        modelled += ", dispersion (Cauchy B " + formatNumber(m.cauchyBUm2) + " um^2) at";
        for (double l : m.wavelengthsNm) modelled += " " + formatNumber(l);
        modelled += " nm";
    } else {
        modelled += ", no dispersion";
    }
    modelled += point && scene.light.radiusMm > 0
                    ? ", a glowing ball of radius " + formatNumber(scene.light.radiusMm) + " mm"
                    : (point ? ", point-like source" : ", parallel beam");
    if (m.type == MaterialType::Refractive && m.slab)
        modelled += ", a slab: flat bottom face at z = " + formatNumber(m.slabBottomZMm) +
                    " mm, index " + formatNumber(m.iorBelow) + " below it";
    if (m.type == MaterialType::Refractive)
        modelled += "; total internal reflection drops the sample";
    std::printf("modelled     %s\n", modelled.c_str());
    std::printf("flux         %.6g W through the aperture", incidentW);
    if (flat)
        std::printf(" (closed form for this flat surface: %.6g W)", flatApertureFluxW(scene, *lo));
    std::printf("\n             %.6g W reaches the receiver (%.2f%%)\n", receivedW,
                incidentW > 0 ? 100.0 * receivedW / incidentW : 0.0);
    if (scene.target.present) {
        std::printf("target       %s (resampled to %d x %d, blur sigma %g px)\n",
                    scene.target.imagePath.c_str(), target.image.width, target.image.height,
                    scene.target.blurSigmaPx);
        std::printf("             read as %s: %s, %s\n", describeEncoding(target).c_str(),
                    target.encoding == ImageEncoding::Srgb ? "decoded to linear light"
                                                           : "values taken as stored",
                    scene.target.irradiance ? "in W/mm^2" : "a relative pattern");
    }
}

}  // namespace

void addInfoCommand(CLI::App& app) {
    auto args = std::make_shared<InfoArgs>();
    CLI::App* cmd = app.add_subcommand("info", "what a scene models and its derived numbers");
    cmd->add_option("scene", args->scene, "scene file (JSON, docs/scene-format.md)")->required();
    cmd->add_option("--surface", args->surface,
                    "surface file (default: the scene's initial surface)");
    cmd->add_flag("--json", args->json, "print JSON instead of text");
    addRenderFlags(cmd, &args->flags);
    cmd->callback([args] { runInfo(*args); });
}

}  // namespace caustic::cli
