// lensmap — procedural meshes: spheres, ellipsoids, tori, boxes, plates, spherical lenses and
// surfaces of revolution (a wine glass among them).
//
// Conventions for every primitive:
// - Faces are CCW seen from outside (outward geometric normals, SignedVolume > 0 when closed).
// - `normals` holds one unit normal per vertex: the exact analytic surface normal where the
//   surface has one (sphere, ellipsoid, torus, lens caps and rim, box faces), the profile's
//   bisector normal for Revolution.
// - Closed shapes are watertight. Smooth ones (Sphere, UvSphere, Ellipsoid, Torus) share every
//   vertex, so CheckEdges(mesh).watertight() holds as generated. Shapes with creases (Box,
//   Plate, SphericalLens, Revolution at sharp profile corners, WineGlass) duplicate the crease
//   vertices so that shading stays sharp there; the duplicates have bit-identical positions,
//   so CheckEdges(WeldByPosition(mesh)).watertight() holds (no cracks).
// - Every primitive has texture coordinates (face-varying, see TriangleMesh; OpenGL convention,
//   v up), mapped per primitive as documented below so that the image reads upright and
//   unmirrored seen from outside: every face's uv triangle is counter-clockwise like the face.
//   Seams duplicate uvs, never positions. Angles about z are measured from +x, counter-clockwise
//   seen from +z (phi = atan2(y, x) in [0, 2 pi)). All uvs lie in [0, 1]^2, except on the
//   icosphere's seam faces (Sphere, Ellipsoid).
// - Parameters are validated; a bad one gives an Error naming the primitive and the parameter.
// - Units are whatever the caller's lengths are.
// - Every primitive can also give its principal curvatures per vertex (`curvature`, when not
//   null), from the surface it samples rather than from the mesh: exact for the analytic
//   surfaces, from the profile polyline for Revolution (see there). A crease vertex's copies
//   each get the curvature of their own smooth side.
#pragma once

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include <vector>

#include "core/expected.h"
#include "mesh/mesh.h"

namespace lensmap::mesh {

// The principal curvatures at a vertex, k1 >= k2 (1/length; > 0 where the surface bends away
// from its outward normal: a sphere of radius r has k1 = k2 = 1/r, a cavity < 0), and the
// unit tangent direction of k1 (any tangent at an umbilic). The convention of fit/curvature.h.
struct PrincipalCurvature {
  double k1 = 0.0, k2 = 0.0;
  glm::dvec3 d1{1.0, 0.0, 0.0};
};
using Curvatures = std::vector<PrincipalCurvature>;  // one per vertex

// Icosphere centred at the origin: an icosahedron whose triangles are split in four
// `subdivisions` times, every vertex projected onto the sphere. 20 * 4^s faces,
// 10 * 4^s + 2 vertices. radius > 0 and finite, 0 <= subdivisions <= 9.
// UVs: equirectangular with the poles on z, u = phi / 2 pi, v = acos(-z / radius) / pi (0 at
// the south pole z = -radius, 1 at the north pole). A face straddling the seam (the half-plane
// y = 0, x > 0), one with corners on both sides of u = 0.5 whose span in u narrows when its
// corners with u < 0.5 take u + 1, takes it, so that no face's uvs span more than half the
// texture: u then exceeds 1 there (u < 1.5 always; by one face's width in practice) and
// textures are sampled with u wrapping (repeat). The pole vertices (x = y = 0, from
// subdivisions 1 on) take, per face, the mean u of the face's other two corners.
Expected<TriangleMesh> Sphere(double radius, int subdivisions, Curvatures* curvature = nullptr);

// Latitude-longitude sphere centred at the origin, poles on the z axis (one vertex each):
// `segments` around z (>= 3), `rings` from pole to pole (>= 2). radius > 0 and finite.
// UVs: the equirectangular mapping of Sphere on the grid: column j (phi = 2 pi j / segments)
// has u = j / segments, ring k from the south pole v = k / rings (= acos(-z / radius) / pi);
// the seam column is duplicated at u = 1, and the pole vertices take, per face, u = (j + 0.5) /
// segments (the mean of the face's other corners).
Expected<TriangleMesh> UvSphere(double radius, int segments, int rings,
                                Curvatures* curvature = nullptr);

// Axis-aligned ellipsoid x^2/a^2 + y^2/b^2 + z^2/c^2 = 1 with radii = (a, b, c), all > 0:
// an icosphere (as Sphere) scaled per axis. Normals are the exact ellipsoid normals
// normalize(p / radii^2). UVs: those of Sphere for the unit-sphere point p / radii, so u =
// atan2(y / b, x / a) / 2 pi and v = acos(-z / c) / pi (the layout stretches with the radii).
Expected<TriangleMesh> Ellipsoid(const glm::dvec3& radii, int subdivisions,
                                 Curvatures* curvature = nullptr);

// Torus around the z axis, centred at the origin: tube centre circle of radius `major` in the
// xy plane, tube radius `minor`, 0 < minor < major. `segments` around z (>= 3), `rings` around
// the tube (>= 3). Analytic volume 2 pi^2 major minor^2.
// UVs: u = phi / 2 pi around z (segment i: i / segments), v = theta / 2 pi around the tube,
// theta = atan2(z, sqrt(x^2 + y^2) - major) from the tube's outer equator, upwards first (ring
// j: j / rings); the seam column and row are duplicated at u = 1 and v = 1.
Expected<TriangleMesh> Torus(double major, double minor, int segments, int rings,
                             Curvatures* curvature = nullptr);

// Axis-aligned box centred at the origin with edge lengths `size` (all > 0). 24 vertices (4
// per face, flat normals), 12 faces.
// UVs: each face the whole [0, 1]^2 square (one uv per vertex, uv_faces == faces), upright and
// unmirrored seen from outside. Side faces have v up along +z and u to the right: +y on the +x
// face, -x on +y, -y on -x, +x on -y (going round counter-clockwise seen from +z). The top
// (+z, seen from above) has u along +x, v along +y; the bottom (-z, seen from below) has u
// along -x, v along +y.
Expected<TriangleMesh> Box(const glm::dvec3& size, Curvatures* curvature = nullptr);

// A parallel plate in the lens frame: x in [-width/2, width/2], y in [-height/2, height/2],
// z in [0, thickness] (the rho1 = rho2 = 0 limit of SphericalLens). A Box otherwise, UVs
// included: the exit face (z = thickness) has u along +x, the entry face (z = 0) u along -x,
// both v along +y, as SphericalLens's caps.
Expected<TriangleMesh> Plate(double width, double height, double thickness,
                             Curvatures* curvature = nullptr);

// A lens with two spherical surfaces, in the lens frame of docs/lens-model.md: optical axis +z,
// surface 1 with its vertex at the origin and centre (0, 0, 1/rho1), surface 2 with its vertex
// at (0, 0, thickness) and centre (0, 0, thickness + 1/rho2). Curvatures are signed, rho > 0
// when the centre lies on the +z side (biconvex: rho1 > 0, rho2 < 0; biconcave: rho1 < 0,
// rho2 > 0); rho = 0 is a plane (1/R with R = infinity gives 0). Units: 1/length.
struct LensShape {
  double rho1 = 0.0;       // curvature of surface 1 (entry, at z = 0)
  double rho2 = 0.0;       // curvature of surface 2 (exit, at z = thickness)
  double thickness = 1.0;  // axial thickness d between the vertices, > 0
  double diameter = 1.0;   // of the rim cylinder, > 0
  int segments = 64;       // around the axis, >= 3
  int rings = 16;          // on each cap from the axis to the rim, >= 1
};

// Edge (rim) thickness of the lens, z2(h) - z1(h) at the rim radius h = diameter / 2, where
// z(r) = rho r^2 / (1 + sqrt(1 - rho^2 r^2)) is a surface's sag. Error when a parameter is out
// of range, when the rim does not fit a sphere (|rho| h > 1: the diameter exceeds the sphere's)
// or when the edge thickness is negative (the caps cross before the rim).
Expected<double> LensEdgeThickness(const LensShape& shape);

// The solid lens: two spherical caps joined by a cylindrical rim of radius diameter / 2.
// Vertex 0 is the vertex of surface 1 at (0, 0, 0); the vertex of surface 2 is exactly
// (0, 0, thickness). Cap vertices lie on their spheres (rings evenly spaced in arc length) and
// carry the sphere's normal; rim vertices are duplicated and carry (x, y, 0) / h. When the edge
// thickness is (numerically) zero the caps meet in one shared ring and there is no rim band.
// Analytic volume: pi h^2 d + S(rho2) - S(rho1), S(rho) = pi h^2 / rho - 2 pi (1 - (1 -
// rho^2 h^2)^(3/2)) / (3 rho^3) (S(0) = 0). Errors as LensEdgeThickness.
// UVs: the caps are projected along the axis onto the disc of the diameter D, one uv per
// vertex: exit cap (surface 2, seen from +z) u = 0.5 + x / D, v = 0.5 + y / D; entry cap
// (surface 1, seen from -z) u = 0.5 - x / D, v = 0.5 + y / D, mirrored in x so that it too reads
// unmirrored from outside. Rim band: u = phi / 2 pi (seam duplicated at u = 1), v from 0 at its
// entry edge to 1 at its exit edge, linear in z.
Expected<TriangleMesh> SphericalLens(const LensShape& shape, Curvatures* curvature = nullptr);

// Surface of revolution about the z axis from a profile polyline of (r, z) points, r >= 0,
// swept in `segments` steps (>= 3). The outward side is to the right of the direction of
// travel in the (r, z) plane (r to the right, z up): a profile running from the bottom of the
// axis out and up around a solid and back to the axis is outward-facing. An end point with
// r = 0 closes the surface there with a single pole vertex; an end with r > 0 leaves a
// circular border (open surface). When both ends lie on the axis the surface is closed and its
// orientation is made outward whatever the profile's direction. Profile corners sharper than
// `crease_degrees` get duplicated vertices (sharp shading); smoother ones share the bisector
// normal. Errors: fewer than 2 points, a non-finite or negative r, an interior point on the
// axis, two consecutive equal points.
// Curvature: along the meridian, that of the circle through a point and its two neighbours in
// its smooth strip (one-sided at a strip's ends: the circle of the end's neighbour; mirrored
// about the axis at a pole; 0 on a strip of 2 points: a cone or cylinder band); along the
// parallel, n_r / r from the normal's radial component n_r (at a pole, the meridian's).
// UVs: u = phi / 2 pi (column j: j / segments, the seam duplicated at u = 1), v = the arc length
// along the profile from its first point over the total length, so v grows in the direction of
// travel (for a closed profile given clockwise, from its last point: the reversed profile's
// first). A pole vertex takes, per face, u = (j + 0.5) / segments.
Expected<TriangleMesh> Revolution(const std::vector<glm::dvec2>& profile, int segments,
                                  double crease_degrees = 30.0, Curvatures* curvature = nullptr);

// A stemmed wine glass standing on z = 0, as a closed solid (foot, stem and a bowl with a
// wall of constant thickness). The bowl's outer surface is a sphere of radius bowl_radius
// centred on the axis at BowlCentreZ() and cut by the lip; the inner surface is the
// concentric sphere of radius bowl_radius - wall. A horizontal ray through the bowl at the
// height of its centre crosses the glass four times (enters, leaves, enters, leaves).
struct WineGlassShape {
  double bowl_radius = 4.0;     // outer radius of the bowl sphere
  double wall = 0.25;           // wall thickness of the bowl, < bowl_radius
  double lip_degrees = 25.0;    // lip latitude above the bowl's equator, in [0, 80]
  double stem_radius = 0.4;     // < bowl_radius, < foot_radius
  double stem_height = 6.0;     // from the top of the foot to where the stem meets the bowl
  double foot_radius = 3.5;     // > stem_radius
  double foot_thickness = 0.3;  // > 0
  int segments = 64;            // around the axis, >= 3
  int arc_points = 32;          // profile points along each bowl arc, >= 2

  // Height of the bowl sphere's centre above z = 0.
  double BowlCentreZ() const;
};

// The WineGlassShape as a Revolution (UVs included: v = 0 at the foot's centre, 1 at the
// bowl's inner bottom). Errors when the parts do not fit (the stem wider than the bowl or
// foot, a wall too thin to close the bowl's bottom, ...).
Expected<TriangleMesh> WineGlass(const WineGlassShape& shape = {}, Curvatures* curvature = nullptr);

// The wine glass's profile polyline (r, z), from (0, 0) round the outside to the inner bottom
// of the bowl on the axis, as given to Revolution.
Expected<std::vector<glm::dvec2>> WineGlassProfile(const WineGlassShape& shape);

}  // namespace lensmap::mesh
