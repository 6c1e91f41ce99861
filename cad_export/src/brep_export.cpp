// An OpenCASCADE translation unit: no OpenMesh header may be included here.
#include "caustic/brep_export.h"

#include <APIHeaderSection_MakeHeader.hxx>
#include <BRepCheck_Analyzer.hxx>
#include <BRepGProp.hxx>
#include <GProp_GProps.hxx>
#include <IFSelect_ReturnStatus.hxx>
#include <IGESControl_Controller.hxx>
#include <IGESControl_Writer.hxx>
#include <Interface_Static.hxx>
#include <STEPControl_Controller.hxx>
#include <STEPControl_Writer.hxx>
#include <ShapeAnalysis_FreeBounds.hxx>
#include <StepBasic_Product.hxx>
#include <StepData_StepModel.hxx>
#include <TCollection_HAsciiString.hxx>
#include <TopExp_Explorer.hxx>
#include <TopTools_HSequenceOfShape.hxx>
#include <TopoDS_Shape.hxx>
#include <chrono>

#include "caustic/base/error.h"
#include "caustic/base/file_util.h"
#include "caustic/occt_part.h"

namespace caustic {

namespace {

double secondsSince(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

BrepSummary summarize(const TopoDS_Shape& shape, const PartSpec& part) {
    BrepSummary s;
    s.valid = BRepCheck_Analyzer(shape).IsValid();
    for (TopExp_Explorer e(shape, TopAbs_SOLID); e.More(); e.Next()) ++s.solids;
    for (TopExp_Explorer e(shape, TopAbs_SHELL); e.More(); e.Next()) ++s.shells;
    for (TopExp_Explorer e(shape, TopAbs_FACE); e.More(); e.Next()) ++s.faces;
    ShapeAnalysis_FreeBounds free(shape);
    long long edges = 0;
    for (TopExp_Explorer e(free.GetClosedWires(), TopAbs_EDGE); e.More(); e.Next()) ++edges;
    for (TopExp_Explorer e(free.GetOpenWires(), TopAbs_EDGE); e.More(); e.Next()) ++edges;
    s.freeEdges = edges;
    // Gauss-Kronrod on the B-spline spans agrees with the exact volume to ~1e-10 for a flat
    // back. A shell's offset face defeats OCCT's integrators (measured on a 64 x 64 mirror:
    // 25 s to 110 s, 1.6e-5 off Steiner's formula, and the area moving with eps): no volume.
    if (s.solids > 0 && part.back == BackKind::Flat) {
        GProp_GProps v;
        BRepGProp::VolumePropertiesGK(shape, v, 1e-9, false, /*IsUseSpan=*/true);
        s.volumeMm3 = v.Mass();
    }
    return s;
}

void writeStep(const TopoDS_Shape& shape, const ExportOptions& o, const std::string& name,
               const std::string& path) {
    // Static parameters reach a writer only when set before it is constructed (its model,
    // with the schema header, is created by the constructor).
    STEPControl_Controller::Init();
    Interface_Static::SetCVal("write.step.schema",
                              o.stepSchema == StepSchema::AP214 ? "AP214IS" : "AP242DIS");
    Interface_Static::SetCVal("write.step.unit", "MM");
    Interface_Static::SetCVal("write.step.product.name", name.c_str());
    writeViaTemporary(path, [&](const std::string& tmp) {
        STEPControl_Writer w;
        if (w.Transfer(shape, STEPControl_AsIs) != IFSelect_RetDone)
            throw InputError(path, "", "OpenCASCADE could not translate the part to STEP");
        // OCCT names the product "<write.step.product.name> 1"; give it the name as is.
        const Handle(StepData_StepModel) model = w.Model();
        const Handle(TCollection_HAsciiString) productName =
            new TCollection_HAsciiString(name.c_str());
        for (Standard_Integer i = 1; i <= model->NbEntities(); ++i) {
            const Handle(StepBasic_Product) p =
                Handle(StepBasic_Product)::DownCast(model->Value(i));
            if (p.IsNull()) continue;
            p->SetId(productName);
            p->SetName(productName);
        }
        APIHeaderSection_MakeHeader header(model);
        header.SetName(new TCollection_HAsciiString(name.c_str()));
        header.SetOriginatingSystem(new TCollection_HAsciiString("caustic 0.1.0"));
        header.SetAuthorValue(1, new TCollection_HAsciiString("caustic"));
        if (w.Write(tmp.c_str()) != IFSelect_RetDone)
            throw InputError(path, "", "cannot write the STEP file (the disk may be full)");
    });
}

void writeIges(const TopoDS_Shape& shape, bool brep, const std::string& name,
               const std::string& path) {
    IGESControl_Controller::Init();
    Interface_Static::SetCVal("write.iges.unit", "MM");
    Interface_Static::SetCVal("write.iges.header.product", name.c_str());
    Interface_Static::SetCVal("write.iges.header.author", "caustic");
    writeViaTemporary(path, [&](const std::string& tmp) {
        IGESControl_Writer w("MM", brep ? 1 : 0);
        if (!w.AddShape(shape))
            throw InputError(path, "", "OpenCASCADE could not translate the part to IGES");
        w.ComputeModel();
        if (!w.Write(tmp.c_str()))
            throw InputError(path, "", "cannot write the IGES file (the disk may be full)");
    });
}

}  // namespace

namespace {

BrepSummary writeShape(const TopoDS_Shape& shape, const PartSpec& part, const ExportOptions& o,
                       const std::string& productName, std::chrono::steady_clock::time_point t0) {
    BrepSummary s = summarize(shape, part);
    s.secondsBuild = secondsSince(t0);
    if (!o.outputs.step.empty()) {
        t0 = std::chrono::steady_clock::now();
        writeStep(shape, o, productName, o.outputs.step);
        s.secondsStep = secondsSince(t0);
    }
    if (!o.outputs.iges.empty()) {
        t0 = std::chrono::steady_clock::now();
        const bool brep =
            o.igesMode == IgesMode::BRep || (o.igesMode == IgesMode::Auto && part.solidInBrep);
        writeIges(shape, brep, productName, o.outputs.iges);
        s.secondsIges = secondsSince(t0);
    }
    return s;
}

}  // namespace

BrepSummary writeBrepFiles(const Surface& surface, const PartSpec& part, const ExportOptions& o,
                           const std::string& productName) {
    silenceOcct();
    const auto t0 = std::chrono::steady_clock::now();
    return writeShape(makePartShape(surface, part), part, o, productName, t0);
}

BrepSummary writeFacetedBrepFiles(const FacetedPart& faceted, const PartSpec& part,
                                  const ExportOptions& o, const std::string& productName) {
    silenceOcct();
    const auto t0 = std::chrono::steady_clock::now();
    return writeShape(makeFacetedShape(faceted, part.solidInBrep), part, o, productName, t0);
}

BrepSummary summarizeBrep(const Surface& surface, const PartSpec& part) {
    silenceOcct();
    const auto t0 = std::chrono::steady_clock::now();
    BrepSummary s = summarize(makePartShape(surface, part), part);
    s.secondsBuild = secondsSince(t0);
    return s;
}

}  // namespace caustic
