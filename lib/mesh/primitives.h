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
// - Parameters are validated; a bad one gives an Error naming the primitive and the parameter.
// - Units are whatever the caller's lengths are.
#pragma once

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include <vector>

#include "core/expected.h"
#include "mesh/mesh.h"

namespace lensmap::mesh {

// Icosphere centred at the origin: an icosahedron whose triangles are split in four
// `subdivisions` times, every vertex projected onto the sphere. 20 * 4^s faces,
// 10 * 4^s + 2 vertices. radius > 0 and finite, 0 <= subdivisions <= 9.
Expected<TriangleMesh> Sphere(double radius, int subdivisions);

// Latitude-longitude sphere centred at the origin, poles on the z axis (one vertex each):
// `segments` around z (>= 3), `rings` from pole to pole (>= 2). radius > 0 and finite.
Expected<TriangleMesh> UvSphere(double radius, int segments, int rings);

// Axis-aligned ellipsoid x^2/a^2 + y^2/b^2 + z^2/c^2 = 1 with radii = (a, b, c), all > 0:
// an icosphere (as Sphere) scaled per axis. Normals are the exact ellipsoid normals
// normalize(p / radii^2).
Expected<TriangleMesh> Ellipsoid(const glm::dvec3& radii, int subdivisions);

// Torus around the z axis, centred at the origin: tube centre circle of radius `major` in the
// xy plane, tube radius `minor`, 0 < minor < major. `segments` around z (>= 3), `rings` around
// the tube (>= 3). Analytic volume 2 pi^2 major minor^2.
Expected<TriangleMesh> Torus(double major, double minor, int segments, int rings);

// Axis-aligned box centred at the origin with edge lengths `size` (all > 0). 24 vertices (4
// per face, flat normals), 12 faces.
Expected<TriangleMesh> Box(const glm::dvec3& size);

// A parallel plate in the lens frame: x in [-width/2, width/2], y in [-height/2, height/2],
// z in [0, thickness] (the rho1 = rho2 = 0 limit of SphericalLens). A Box otherwise.
Expected<TriangleMesh> Plate(double width, double height, double thickness);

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
Expected<TriangleMesh> SphericalLens(const LensShape& shape);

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
Expected<TriangleMesh> Revolution(const std::vector<glm::dvec2>& profile, int segments,
                                  double crease_degrees = 30.0);

// A stemmed wine glass standing on z = 0, as a closed solid (foot, stem and a bowl with a
// wall of constant thickness). The bowl's outer surface is a sphere of radius bowl_radius
// centred on the axis at bowl_centre_z() and cut by the lip; the inner surface is the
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
  double bowl_centre_z() const;
};

// The WineGlassShape as a Revolution. Errors when the parts do not fit (the stem wider than
// the bowl or foot, a wall too thin to close the bowl's bottom, ...).
Expected<TriangleMesh> WineGlass(const WineGlassShape& shape = {});

// The wine glass's profile polyline (r, z), from (0, 0) round the outside to the inner bottom
// of the bowl on the axis, as given to Revolution.
Expected<std::vector<glm::dvec2>> WineGlassProfile(const WineGlassShape& shape);

}  // namespace lensmap::mesh
