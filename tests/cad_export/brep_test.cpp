// STEP and IGES, read back by OpenCASCADE: valid B-reps in millimetres whose freeform face
// is our surface (10,000 random points within 1e-6 mm) and whose solids have the exact
// volume; for a mesh or a facet grid, one valid solid of planar faces (one per triangle or
// facet, wall and back) of the analytic volume. An OpenCASCADE translation unit: no OpenMesh
// header here.
#include <gtest/gtest.h>

#include <BRepCheck_Analyzer.hxx>
#include <BRepGProp.hxx>
#include <BRep_Tool.hxx>
#include <GProp_GProps.hxx>
#include <GeomAPI_ProjectPointOnSurf.hxx>
#include <Geom_BSplineSurface.hxx>
#include <Geom_Plane.hxx>
#include <IFSelect_ReturnStatus.hxx>
#include <IGESControl_Reader.hxx>
#include <STEPControl_Reader.hxx>
#include <TColStd_SequenceOfAsciiString.hxx>
#include <TopExp_Explorer.hxx>
#include <TopoDS.hxx>
#include <cmath>
#include <cstdio>
#include <random>

#include "cad_fixtures.h"
#include "caustic/cad_export.h"
#include "caustic/occt_part.h"

namespace caustic {
namespace {

namespace fs = std::filesystem;

TopoDS_Shape readStep(const std::string& path, std::string* lengthUnit) {
    silenceOcct();
    STEPControl_Reader r;
    EXPECT_EQ(r.ReadFile(path.c_str()), IFSelect_RetDone) << path;
    TColStd_SequenceOfAsciiString length, angle, solid;
    r.FileUnits(length, angle, solid);
    if (length.Length() > 0) *lengthUnit = length.Value(1).ToCString();
    r.TransferRoots();
    return r.OneShape();
}

TopoDS_Shape readIges(const std::string& path) {
    silenceOcct();
    IGESControl_Reader r;
    EXPECT_EQ(r.ReadFile(path.c_str()), IFSelect_RetDone) << path;
    r.TransferRoots();
    return r.OneShape();
}

// The face whose surface is a B-spline spanning exactly the aperture.
Handle(Geom_BSplineSurface) freeformSurface(const TopoDS_Shape& shape, const Aperture& ap) {
    for (TopExp_Explorer e(shape, TopAbs_FACE); e.More(); e.Next()) {
        Handle(Geom_BSplineSurface) b =
            Handle(Geom_BSplineSurface)::DownCast(BRep_Tool::Surface(TopoDS::Face(e.Current())));
        if (b.IsNull()) continue;
        double u1, u2, v1, v2;
        b->Bounds(u1, u2, v1, v2);
        if (std::fabs(u1 - ap.x0Mm) < 1e-9 && std::fabs(u2 - ap.x1Mm) < 1e-9 &&
            std::fabs(v1 - ap.y0Mm) < 1e-9 && std::fabs(v2 - ap.y1Mm) < 1e-9)
            return b;
    }
    return {};
}

struct Fit {
    double parametric = 0;  // max |S(x, y) - (x, y, z(x, y))|
    double projected = 0;   // max distance of our points to the surface (projection)
};

// projections: how many of the points are also projected onto the surface (slow).
Fit compare(const Handle(Geom_BSplineSurface) & b, const Surface& s, int projections) {
    std::mt19937 rng(5);
    const Aperture& ap = s.aperture();
    std::uniform_real_distribution<double> ux(ap.x0Mm, ap.x1Mm), uy(ap.y0Mm, ap.y1Mm);
    GeomAPI_ProjectPointOnSurf proj;
    if (projections > 0) proj.Init(b, ap.x0Mm, ap.x1Mm, ap.y0Mm, ap.y1Mm);
    Fit f;
    for (int k = 0; k < 10000; ++k) {
        const double x = ux(rng), y = uy(rng), z = s.heightAt(x, y);
        const gp_Pnt p = b->Value(x, y);
        f.parametric = std::max(f.parametric, p.Distance(gp_Pnt(x, y, z)));
        if (k < projections) {
            proj.Perform(gp_Pnt(x, y, z));
            f.projected = std::max(f.projected, proj.LowerDistance());
        }
    }
    return f;
}

double volumeOf(const TopoDS_Shape& shape) {
    GProp_GProps v;
    BRepGProp::VolumePropertiesGK(shape, v, 1e-9, false, true);
    return v.Mass();
}

int count(const TopoDS_Shape& shape, TopAbs_ShapeEnum what) {
    int n = 0;
    for (TopExp_Explorer e(shape, what); e.More(); e.Next()) ++n;
    return n;
}

struct Export {
    const char* name;
    Surface surface;
    Scene scene;
    bool solid;
    std::optional<BackKind> back;
    double thicknessMm;
    StepSchema schema;
};

std::vector<Export> exports() {
    const Surface big = loadSurface(test::sourcePath("samples/water/ripple64_surface.json"));
    const Scene big64 = loadScene(test::sourcePath("samples/water/scene64.json")).scene;
    Scene above = test::waterScene().scene;
    above.material.ior = 1.0;
    above.material.iorOutside = 1.5;
    return {
        {"water face",
         test::waterSurface(),
         test::waterScene().scene,
         false,
         {},
         6,
         StepSchema::AP214},
        {"lens blank",
         test::waterSurface(),
         test::waterScene().scene,
         true,
         {},
         6,
         StepSchema::AP242},
        {"blank above", test::waterSurface(), above, true, {}, 5, StepSchema::AP214},
        {"64x64 blank", big, big64, true, {}, 7, StepSchema::AP214},
        {"mirror shell",
         test::reflectorSurface(),
         test::reflectorScene().scene,
         true,
         {},
         3,
         StepSchema::AP214},
        {"mirror block", test::reflectorSurface(), test::reflectorScene().scene, true,
         BackKind::Flat, 16, StepSchema::AP242},
    };
}

TEST(CadBrep, ConversionToOcctIsExactAndClamped) {
    for (const Export& x : exports()) {
        const Surface& s = x.surface;
        const Handle(Geom_BSplineSurface) b = toOcctSurface(s);
        EXPECT_EQ(b->NbUPoles(), s.nx()) << x.name;
        EXPECT_EQ(b->NbVPoles(), s.ny()) << x.name;
        EXPECT_EQ(b->UDegree(), 3);
        EXPECT_EQ(b->VDegree(), 3);
        EXPECT_EQ(b->UMultiplicity(1), 4) << x.name;
        EXPECT_EQ(b->UMultiplicity(b->NbUKnots()), 4) << x.name;
        EXPECT_EQ(b->VMultiplicity(1), 4) << x.name;
        EXPECT_EQ(b->Continuity(), GeomAbs_C2) << x.name;
        EXPECT_FALSE(b->IsUPeriodic());
        // The clamped surface passes through its corner poles: the aperture's corners.
        EXPECT_NEAR(b->Pole(1, 1).Z(), s.heightAt(s.aperture().x0Mm, s.aperture().y0Mm), 1e-12);
        EXPECT_LE(compare(b, s, 0).parametric, 1e-10) << x.name;
    }
}

TEST(CadBrep, StepAndIgesReadBackAsTheExactSurfaceInMillimetres) {
    const fs::path dir = test::freshDir();
    for (const Export& x : exports()) {
        ExportOptions o;
        o.solid = x.solid;
        o.back = x.back;
        o.thicknessMm = x.thicknessMm;
        o.stepSchema = x.schema;
        o.productName = std::string("probe ") + x.name;
        o.outputs.step = (dir / "part.step").string();
        o.outputs.iges = (dir / "part.iges").string();
        const ManufacturabilityReport r = exportSurface(x.surface, x.scene, o);
        ASSERT_TRUE(r.brep && r.brep->valid) << x.name;

        std::string unit;
        const TopoDS_Shape step = readStep(o.outputs.step, &unit);
        const TopoDS_Shape iges = readIges(o.outputs.iges);
        EXPECT_EQ(unit, "millimetre") << x.name;
        const std::string text = test::slurp(o.outputs.step);
        EXPECT_NE(text.find(x.schema == StepSchema::AP214 ? "AUTOMOTIVE_DESIGN"
                                                          : "AP242_MANAGED_MODEL_BASED"),
                  std::string::npos)
            << x.name;
        EXPECT_NE(text.find("SI_UNIT(.MILLI.,.METRE.)"), std::string::npos) << x.name;
        EXPECT_NE(text.find("PRODUCT('" + o.productName + "'"), std::string::npos) << x.name;
        EXPECT_NE(test::slurp(o.outputs.iges).find("2HMM"), std::string::npos) << x.name;

        for (const auto& [format, shape] : {std::pair{"STEP", step}, {"IGES", iges}}) {
            EXPECT_TRUE(BRepCheck_Analyzer(shape).IsValid()) << x.name << " " << format;
            EXPECT_EQ(count(shape, TopAbs_SOLID), x.solid ? 1 : 0) << x.name << " " << format;
            const Handle(Geom_BSplineSurface) b = freeformSurface(shape, x.surface.aperture());
            ASSERT_FALSE(b.IsNull()) << x.name << " " << format;
            EXPECT_EQ(b->NbUPoles(), x.surface.nx());
            const Fit f = compare(b, x.surface, 100);
            EXPECT_LE(f.parametric, 1e-6) << x.name << " " << format;
            EXPECT_LE(f.projected, 1e-6) << x.name << " " << format;
            std::printf("[ figures  ] %-12s %s: max |S - ours| %.2e mm (projected %.2e mm)\n",
                        x.name, format, f.parametric, f.projected);
        }
    }
    fs::remove_all(dir);
}

TEST(CadBrep, SolidVolumeIsTheHeightIntegralOrSteinersFormula) {
    const fs::path dir = test::freshDir();
    for (const Export& x : exports()) {
        if (!x.solid) continue;
        ExportOptions o;
        o.solid = true;
        o.back = x.back;
        o.thicknessMm = x.thicknessMm;
        o.outputs.step = (dir / "part.step").string();
        o.outputs.iges = (dir / "part.iges").string();
        const ManufacturabilityReport r = exportSurface(x.surface, x.scene, o);
        std::string unit;
        const double step = volumeOf(readStep(o.outputs.step, &unit));
        const double iges = volumeOf(readIges(o.outputs.iges));
        // Flat: integral of (z - back) over the aperture, exact; shell: Steiner's formula,
        // an 8-point Gauss rule per span.
        const double exact = r.volumeMm3;
        const double rel = r.part.back == BackKind::Flat ? 1e-9 : 1e-7;
        EXPECT_NEAR(step, exact, rel * exact) << x.name;
        EXPECT_NEAR(iges, exact, rel * exact) << x.name;
        EXPECT_EQ(r.brep->faces, 6) << x.name;
        EXPECT_EQ(r.brep->freeEdges, 0) << x.name;
        std::printf("[ figures  ] %-12s volume exact %.9g, STEP %.9g (%.1e), IGES %.9g mm^3\n",
                    x.name, exact, step, (step - exact) / exact, iges);
    }
    fs::remove_all(dir);
}

TEST(CadBrep, MeshAndFacetPartsReadBackAsOnePlanarSolidOfTheAnalyticVolume) {
    const fs::path dir = test::freshDir();
    const struct {
        const char* name;
        Surface surface;
        bool above;
    } cases[] = {{"mesh", test::noisyMesh(), false},
                 {"mesh above", test::noisyMesh(), true},
                 {"facets", test::randomFacets(), false},
                 {"facets above", test::randomFacets(), true}};
    for (const auto& c : cases) {
        Scene scene = test::sceneFor(c.surface, test::waterScene().scene);
        if (c.above) {
            scene.material.ior = 1.0;
            scene.material.iorOutside = 1.5;
        }
        for (const bool solid : {true, false}) {
            ExportOptions o;
            o.solid = solid;
            o.thicknessMm = 6;
            o.outputs.step = (dir / "part.step").string();
            o.outputs.iges = (dir / "part.iges").string();
            const ManufacturabilityReport r = exportSurface(c.surface, scene, o);
            ASSERT_TRUE(r.brep && r.brep->valid) << c.name;
            const double exact = test::analyticVolume(c.surface, r.part.backZMm, r.part.side);
            std::string unit;
            for (const auto& [format, shape] : {std::pair{"STEP", readStep(o.outputs.step, &unit)},
                                                {"IGES", readIges(o.outputs.iges)}}) {
                const std::string what =
                    std::string(c.name) + " " + format + (solid ? " solid" : " face");
                EXPECT_TRUE(BRepCheck_Analyzer(shape).IsValid()) << what;
                int planes = 0;
                for (TopExp_Explorer e(shape, TopAbs_FACE); e.More(); e.Next())
                    if (!Handle(Geom_Plane)::DownCast(BRep_Tool::Surface(TopoDS::Face(e.Current())))
                             .IsNull())
                        ++planes;
                EXPECT_EQ(count(shape, TopAbs_FACE), r.brep->faces) << what;
                EXPECT_EQ(planes, r.brep->faces) << what;
                if (!solid) {
                    EXPECT_EQ(count(shape, TopAbs_SOLID), 0) << what;
                    continue;
                }
                EXPECT_EQ(count(shape, TopAbs_SOLID), 1) << what;
                // One face per triangle or facet, per wall, and the back.
                EXPECT_EQ(r.brep->freeEdges, 0) << what;
                const double v = volumeOf(shape);
                EXPECT_NEAR(v, r.volumeMm3, 1e-9 * exact) << what;
                EXPECT_NEAR(v, exact, 1e-6 * exact) << what;
                std::printf(
                    "[ figures  ] %-12s %s: %d planar faces, volume %.9g mm^3, analytic "
                    "%.9g (%.1e)\n",
                    c.name, format, planes, v, exact, (v - exact) / exact);
            }
        }
    }
    fs::remove_all(dir);
}

}  // namespace
}  // namespace caustic
