// Writing a part's mesh (part_mesh.h) through OpenMesh: STL (binary by default, ASCII on
// request), OBJ and PLY (binary), each atomically. This header names no OpenMesh type, so
// any translation unit may include it (OpenMesh and OpenCASCADE headers must never meet).
//
// Every format stores single-precision coordinates (OpenMesh's writers convert to float):
// a resolution of 6e-8 of the coordinate, 0.004 um at 100 mm.
#pragma once

#include <string>
#include <vector>

#include "caustic/part_mesh.h"

namespace caustic {

enum class MeshFormat { Stl, Obj, Ply };

// What OpenMesh makes of a triangle mesh: a closed, consistently oriented 2-manifold of
// genus 0 has no boundary half-edges, no non-manifold vertices, no rejected faces and Euler
// characteristic V - E + F = 2.
struct MeshTopology {
    long long vertices = 0, edges = 0, faces = 0;
    long long boundaryHalfedges = 0;
    long long nonManifoldVertices = 0;
    long long rejectedFaces = 0;  // add_face refused them (complex edge or vertex)
    long long euler() const { return vertices - edges + faces; }
    bool closedManifold() const {
        return boundaryHalfedges == 0 && nonManifoldVertices == 0 && rejectedFaces == 0;
    }
};

// The format a path's extension asks for (.stl, .obj, .ply, any case). Raises InputError
// (file = path) for any other extension, or when it differs from `expected`.
MeshFormat meshFormatOf(const std::string& path, MeshFormat expected);

// Checks the mesh's topology through OpenMesh.
MeshTopology meshTopology(const PartMesh& mesh);

// Writes the mesh to each path (atomically: a temporary beside it, then a rename). An empty
// path is skipped. Raises InputError when a path cannot be written.
void writeMeshFiles(const PartMesh& mesh, const std::string& stlPath, bool asciiStl,
                    const std::string& objPath, const std::string& plyPath);

// Reads a mesh file back through OpenMesh (merging coincident vertices as its STL reader
// does): its topology and its vertices and triangles.
MeshTopology readMeshFile(const std::string& path, std::vector<Vec3d>* vertices,
                          std::vector<std::array<std::int32_t, 3>>* triangles);

}  // namespace caustic
