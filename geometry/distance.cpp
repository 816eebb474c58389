#include "geometry/distance.hpp"

#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision_object.h>
#include <fcl/narrowphase/distance.h>
#include <fcl/narrowphase/detail/gjk_solver_libccd.h>
#include <fcl/narrowphase/detail/traversal/collision_node.h>
#include <fcl/narrowphase/detail/traversal/distance/mesh_shape_distance_traversal_node.h>

#include <algorithm>
#include <stdexcept>

namespace ringflow::geometry {

struct SurfaceDistance::Impl {
  std::shared_ptr<fcl::BVHModel<fcl::OBBRSSd>> model;
  std::unique_ptr<fcl::CollisionObjectd> object;
  std::shared_ptr<fcl::Sphered> point;
};

SurfaceDistance::SurfaceDistance(const TriangleMesh& mesh) : impl_(std::make_unique<Impl>()) {
  std::vector<fcl::Vector3d> vertices;
  vertices.reserve(mesh.vertices.size());
  for (const auto& v : mesh.vertices) vertices.emplace_back(v[0], v[1], v[2]);
  std::vector<fcl::Triangle> triangles;
  triangles.reserve(mesh.triangles.size());
  for (const auto& t : mesh.triangles) triangles.emplace_back(t[0], t[1], t[2]);
  impl_->model = std::make_shared<fcl::BVHModel<fcl::OBBRSSd>>();
  if (impl_->model->beginModel(static_cast<int>(triangles.size()), static_cast<int>(vertices.size())) != fcl::BVH_OK ||
      impl_->model->addSubModel(vertices, triangles) != fcl::BVH_OK || impl_->model->endModel() != fcl::BVH_OK)
    throw std::runtime_error("FCL: cannot build the BVH of the mesh");
  impl_->object = std::make_unique<fcl::CollisionObjectd>(impl_->model, fcl::Transform3d::Identity());
  impl_->point = std::make_shared<fcl::Sphered>(0.0);
}

SurfaceDistance::~SurfaceDistance() = default;

Real SurfaceDistance::distance(const Vec3& p) const {
  fcl::Transform3d tf = fcl::Transform3d::Identity();
  tf.translation() = fcl::Vector3d(p[0], p[1], p[2]);
  const fcl::CollisionObjectd probe(impl_->point, tf);
  fcl::DistanceRequestd request;
  fcl::DistanceResultd result;
  fcl::distance(impl_->object.get(), &probe, request, result);
  return std::max(0.0, result.min_distance);
}

SurfaceDistance::Closest SurfaceDistance::closest(const Vec3& p) const {
  // fcl::distance's own entry computes the sphere's bounding volume through
  // Sphere::getBoundVertices (a std::vector per query); the traversal node is set up here as
  // setupMeshShapeDistanceOrientedNode does, with the OBBRSS of the point written directly, so a
  // query allocates nothing.
  using Solver = fcl::detail::GJKSolver_libccd<double>;
  fcl::detail::MeshShapeDistanceTraversalNodeOBBRSS<fcl::Sphered, Solver> node;
  fcl::DistanceRequestd request;
  request.enable_nearest_points = true;
  fcl::DistanceResultd result;
  Solver solver;
  solver.distance_tolerance = request.distance_tolerance;
  fcl::Transform3d tf = fcl::Transform3d::Identity();
  tf.translation() = fcl::Vector3d(p[0], p[1], p[2]);
  node.request = request;
  node.result = &result;
  node.model1 = impl_->model.get();
  node.tf1 = fcl::Transform3d::Identity();
  node.model2 = impl_->point.get();
  node.tf2 = tf;
  node.nsolver = &solver;
  node.vertices = impl_->model->vertices;
  node.tri_indices = impl_->model->tri_indices;
  fcl::OBBRSSd& bv = node.model2_bv;
  bv.obb.axis.setIdentity();
  bv.obb.To = tf.translation();
  bv.obb.extent.setZero();
  bv.rss.axis.setIdentity();
  bv.rss.To = tf.translation();
  bv.rss.l[0] = bv.rss.l[1] = 0.0;
  bv.rss.r = 0.0;
  fcl::detail::distance(&node);
  Closest c;
  c.distance = std::max(0.0, result.min_distance);
  c.point = {result.nearest_points[0][0], result.nearest_points[0][1], result.nearest_points[0][2]};
  c.triangle = result.b1 >= 0 ? static_cast<std::size_t>(result.b1) : 0;
  return c;
}

}  // namespace ringflow::geometry
