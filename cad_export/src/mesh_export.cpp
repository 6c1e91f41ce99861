// The OpenMesh translation unit: no OpenCASCADE header may be included here (its Handle
// macro breaks OpenMesh's headers).
#include "caustic/mesh_export.h"

// MeshIO before the kernel headers (OpenMesh's requirement).
#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <algorithm>
#include <cctype>
#include <filesystem>

#include "caustic/base/error.h"
#include "caustic/base/file_util.h"

namespace caustic {

namespace {

struct DoubleTraits : OpenMesh::DefaultTraits {
    typedef OpenMesh::Vec3d Point;
    typedef OpenMesh::Vec3d Normal;
};
using TriMesh = OpenMesh::TriMesh_ArrayKernelT<DoubleTraits>;

// OpenMesh logs every write ("[STLWriter] : write binary file") to stderr.
void silenceOpenMesh() {
    static const bool once = [] {
        omlog().disable();
        omout().disable();
        return true;
    }();
    (void)once;
}

MeshTopology topologyOf(const TriMesh& m, long long rejected) {
    MeshTopology t;
    t.vertices = static_cast<long long>(m.n_vertices());
    t.edges = static_cast<long long>(m.n_edges());
    t.faces = static_cast<long long>(m.n_faces());
    t.rejectedFaces = rejected;
    for (auto h : m.halfedges())
        if (m.is_boundary(h)) ++t.boundaryHalfedges;
    for (auto v : m.vertices())
        if (!m.is_manifold(v)) ++t.nonManifoldVertices;
    return t;
}

// singlePrecision: the vertices rounded to float, as every file stores them, so that the
// facet normals an STL writer computes are those of the stored triangles (a thin triangle's
// normal moves with the rounding of its vertices; admesh would "fix" it otherwise).
TriMesh toOpenMesh(const PartMesh& mesh, long long* rejected, bool singlePrecision = false) {
    TriMesh m;
    m.reserve(mesh.verticesMm.size(), mesh.verticesMm.size() + mesh.triangles.size(),
              mesh.triangles.size());
    std::vector<TriMesh::VertexHandle> vh;
    vh.reserve(mesh.verticesMm.size());
    auto round = [singlePrecision](double v) {
        return singlePrecision ? static_cast<double>(static_cast<float>(v)) : v;
    };
    for (const Vec3d& p : mesh.verticesMm)
        vh.push_back(m.add_vertex(TriMesh::Point(round(p.x), round(p.y), round(p.z))));
    *rejected = 0;
    for (const auto& t : mesh.triangles)
        if (!m.add_face(vh[t[0]], vh[t[1]], vh[t[2]]).is_valid()) ++*rejected;
    return m;
}

std::string lowerExtension(const std::string& path) {
    std::string e = std::filesystem::path(path).extension().string();
    std::transform(e.begin(), e.end(), e.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return e;
}

void writeOne(const TriMesh& m, const std::string& path, MeshFormat format, bool binary) {
    writeViaTemporary(path, [&](const std::string& tmp) {
        // OpenMesh picks its writer by extension: give the temporary the canonical one.
        const std::string ext = format == MeshFormat::Stl   ? ".stl"
                                : format == MeshFormat::Obj ? ".obj"
                                                            : ".ply";
        const std::string target = lowerExtension(tmp) == ext ? tmp : tmp + ext;
        OpenMesh::IO::Options opt;
        if (binary) opt += OpenMesh::IO::Options::Binary;
        const bool ok = OpenMesh::IO::write_mesh(m, target, opt, 17);
        if (target != tmp) {
            std::error_code ec;
            if (ok) std::filesystem::rename(target, tmp, ec);
            if (!ok || ec) std::filesystem::remove(target, ec);
        }
        if (!ok) throw InputError(path, "", "cannot write the mesh (the disk may be full)");
    });
}

}  // namespace

MeshFormat meshFormatOf(const std::string& path, MeshFormat expected) {
    const std::string e = lowerExtension(path);
    const char* want = expected == MeshFormat::Stl   ? ".stl"
                       : expected == MeshFormat::Obj ? ".obj"
                                                     : ".ply";
    if (e != want)
        throw InputError(path, "", std::string("expected a file name ending in ") + want);
    return expected;
}

MeshTopology meshTopology(const PartMesh& mesh) {
    long long rejected = 0;
    const TriMesh m = toOpenMesh(mesh, &rejected);
    return topologyOf(m, rejected);
}

void writeMeshFiles(const PartMesh& mesh, const std::string& stlPath, bool asciiStl,
                    const std::string& objPath, const std::string& plyPath) {
    silenceOpenMesh();
    long long rejected = 0;
    const TriMesh m = toOpenMesh(mesh, &rejected, /*singlePrecision=*/true);
    CAUSTIC_CHECK_EQ(rejected, 0ll);
    if (!stlPath.empty()) writeOne(m, stlPath, MeshFormat::Stl, !asciiStl);
    if (!objPath.empty()) writeOne(m, objPath, MeshFormat::Obj, false);
    if (!plyPath.empty()) writeOne(m, plyPath, MeshFormat::Ply, true);
}

MeshTopology readMeshFile(const std::string& path, std::vector<Vec3d>* vertices,
                          std::vector<std::array<std::int32_t, 3>>* triangles) {
    silenceOpenMesh();
    TriMesh m;
    if (!OpenMesh::IO::read_mesh(m, path))
        throw InputError(path, "", "cannot read the mesh (expected an STL, OBJ or PLY file)");
    vertices->clear();
    triangles->clear();
    for (auto v : m.vertices()) {
        const auto& p = m.point(v);
        vertices->push_back({p[0], p[1], p[2]});
    }
    for (auto f : m.faces()) {
        std::array<std::int32_t, 3> t{};
        int k = 0;
        for (auto v : m.fv_range(f))
            if (k < 3) t[k++] = static_cast<std::int32_t>(v.idx());
        triangles->push_back(t);
    }
    return topologyOf(m, 0);
}

}  // namespace caustic
