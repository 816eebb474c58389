#pragma once
// The penetration guard (core/bodies.hpp: PenetrationGuard) over the moving [[body]]s of a scene:
// a fluid particle that ended a step deeper inside a body's material than the tolerance is moved
// back along the normal to that depth below the nearest surface point (the least move), and the
// normal component of its velocity relative to the body there (BodyState::velocity_at) is set to
// zero (the tangential part is kept). Everything is done in the body's reference frame (the shape
// as written in the scene, BodyState::to_reference / place).
//
// Shapes (the material of each):
// - box: exact; solid = inside min..max, container = outside (2D: x, y only);
// - cylinder: exact; 2D a disc about z, 3D finite with its caps (|s| <= length / 2 along axis);
//   solid = inside, container = outside;
// - annulus: exact; material inside inner_radius and outside outer_radius; in 3D the fluid is the
//   annular cavity of `length`, closed at its ends (as a 3D container cylinder is);
// - mesh: the nearest point from FCL's BVH distance (SurfaceDistance::closest), recomputed exactly
//   on the triangle FCL reports (which also gives the nearest feature: face, edge or vertex). The
//   sign, for points in grid cells the surface crosses, is the angle-weighted pseudo-normal of that
//   feature (Baerentzen & Aanaes 2005: exact for a closed, consistently oriented mesh without
//   self-intersections); cells the surface does not touch are classified once, at construction,
//   by the row-crossing inside test (inside.hpp), and particles in fluid cells cost no query.
//   The mesh must be closed and consistently oriented (InputError otherwise).
//   2D: the mesh as load_scene_mesh lays it is cut by z = 0 into its outline (segments welded
//   into closed polygons), and the guard measures the in-plane distance to that outline (an open
//   prism of the outline extruded along z goes to FCL): the 3D distance to the mesh itself is
//   wrong near a face parallel to the slice (a thin slab, a sphere cut off its equator).
//
// Cost: one bounding-sphere test per particle and body (solids), one grid lookup near it, an FCL
// query only within a cell of the surface or inside the material; docs/geometry.md
// ("Penetration guard") gives the measured cost. correct() is OpenMP-parallel over the
// particles and allocates nothing; the guard is immutable after construction.
#include <memory>

#include "core/bodies.hpp"
#include "model/scene.hpp"

namespace ringflow::geometry {

// nullptr when no body moves(); otherwise a guard over the moving bodies, whose correct() takes
// one BodyState per scene body (the scene's [[body]] order). Meshes are loaded with
// load_scene_mesh (key "body[i]"); InputError for an open or inconsistently oriented mesh, or a
// 2D slice that does not cut the mesh.
std::unique_ptr<PenetrationGuard> make_penetration_guard(const Scene& scene);

// A fluid particle counts as inside a body once it is deeper than `tolerance` spacings below the
// surface. The default, 0.5, is the wall layer's mid-line: a particle between the surface and
// there (the fluid's particles fluctuate about l0/2 outside it) still meets the wall layer's
// full repulsion, and moving it would only shake the flow (measured on a rotating 2D pump slice at
// l0 = 2 mm, dt = 0.1 ms: blew up at t = 5 ms with tolerance 0, at 12 ms with 0.5; docs/bodies.md).
// 0 puts back every particle past the surface.
constexpr Real kDefaultPenetrationTolerance = 0.5;
std::unique_ptr<PenetrationGuard> make_penetration_guard(const Scene& scene, Real tolerance);


}  // namespace ringflow::geometry
