#include "rigid/rigid_world.hpp"

#include <btBulletDynamicsCommon.h>

#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "model/motions.hpp"

namespace ringflow {

namespace {

btVector3 to_bullet(const Vec3& v) { return {v[0], v[1], v[2]}; }
Vec3 from_bullet(const btVector3& v) { return {v.x(), v.y(), v.z()}; }

btMatrix3x3 to_bullet(const std::array<Real, 9>& r) {  // both row-major
  return {r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8]};
}
std::array<Real, 9> from_bullet(const btMatrix3x3& m) {
  return {m[0][0], m[0][1], m[0][2], m[1][0], m[1][1], m[1][2], m[2][0], m[2][1], m[2][2]};
}

// A right-handed orthonormal frame (e1, e2, axis) as the columns of a matrix: the free body's
// local frame, whose local z is the hinge axis.
btMatrix3x3 frame_with_z_along(const Vec3& axis) {
  // Start from the coordinate axis least aligned with `axis`.
  Vec3 helper{1.0, 0.0, 0.0};
  if (std::abs(axis[1]) < std::abs(axis[0]) && std::abs(axis[1]) <= std::abs(axis[2])) helper = {0.0, 1.0, 0.0};
  else if (std::abs(axis[2]) < std::abs(axis[0])) helper = {0.0, 0.0, 1.0};
  Vec3 e1 = cross(helper, axis);
  const Real length = std::sqrt(dot(e1, e1));
  e1 = {e1[0] / length, e1[1] / length, e1[2] / length};
  const Vec3 e2 = cross(axis, e1);
  return {e1[0], e2[0], axis[0], e1[1], e2[1], axis[1], e1[2], e2[2], axis[2]};
}



// Hands Bullet the pose of a prescribed law at the time set before each step (Bullet reads it in
// btDiscreteDynamicsWorld::saveKinematicState, at the start of stepSimulation).
class PrescribedMotionState : public btMotionState {
 public:
  PrescribedMotionState(const MotionSpec& motion, int dimension) : motion_(motion), dimension_(dimension) {}
  void set_time(Real t) { time_ = t; }
  void getWorldTransform(btTransform& pose) const override {
    const BodyState state = prescribed_state(motion_, dimension_, time_);
    pose.setBasis(to_bullet(state.rotation));
    pose.setOrigin(to_bullet(state.center));
  }
  void setWorldTransform(const btTransform&) override {}  // Bullet never moves a kinematic body

 private:
  const MotionSpec& motion_;
  int dimension_;
  Real time_ = 0.0;
};

}  // namespace

struct RigidWorld::Impl {
  struct Body {
    const BodySpec* spec = nullptr;
    Vec3 axis{0.0, 0.0, 1.0};
    bool free = false;
    btMatrix3x3 local_frame = btMatrix3x3::getIdentity();  // body-local axes (columns) at angle 0
    std::unique_ptr<PrescribedMotionState> motion_state;   // kinematic bodies
    std::unique_ptr<btRigidBody> rigid_body;
    std::unique_ptr<btHingeConstraint> hinge;              // free bodies
    Real free_angle = 0.0;                                 // accumulated in double [rad]
  };

  explicit Impl(const Scene& scene);
  ~Impl();
  void add_kinematic(Body& body);
  void add_free(Body& body);

  Scene scene;  // a copy: the bodies' motions must outlive the caller's scene
  int dimension = 2;
  std::unique_ptr<btDefaultCollisionConfiguration> collision_configuration;
  std::unique_ptr<btCollisionDispatcher> dispatcher;
  std::unique_ptr<btDbvtBroadphase> broadphase;
  std::unique_ptr<btSequentialImpulseConstraintSolver> solver;
  std::unique_ptr<btDiscreteDynamicsWorld> world;
  btEmptyShape shape;  // every body: Bullet needs a shape to simulate it; no contacts (mask 0)
  std::vector<Body> bodies;
  std::vector<BodyState> states;
  Real time = 0.0;
};

namespace {

// Bodies collide with nothing in Bullet: the fluid and the penetration guard handle contact.
constexpr int kBodyGroup = 1;
constexpr int kCollidesWithNothing = 0;

void validate(const Scene& scene, const BodySpec& body) {
  const MotionSpec& m = body.motion;
  const std::string key = "body." + body.name + ".motion";
  const std::string file = scene.file_label();
  try {
    (void)motion_axis(m, scene.simulation.dimension);
  } catch (const std::invalid_argument&) {
    throw InputError(file, key + ".axis", "must be a non-zero vector");
  }
  if (m.type == MotionType::FreeRotation && !(m.inertia > 0.0)) {
    throw InputError(file, key + ".inertia", "a free rotation needs a positive moment of inertia");
  }
  if (m.type == MotionType::Table) {
    if (m.table_time.empty() || m.table_time.size() != m.table_value.size()) {
      throw InputError(file, key + ".file", "the motion table is empty or its columns differ in length");
    }
    for (std::size_t i = 1; i < m.table_time.size(); ++i) {
      if (!(m.table_time[i] > m.table_time[i - 1])) {
        throw InputError(file, key + ".file", "the table's times must increase strictly");
      }
    }
  }
}

}  // namespace

RigidWorld::Impl::Impl(const Scene& scene_in) : scene(scene_in), dimension(scene_in.simulation.dimension) {
  for (const BodySpec& spec : scene.bodies) validate(scene, spec);

  collision_configuration = std::make_unique<btDefaultCollisionConfiguration>();
  dispatcher = std::make_unique<btCollisionDispatcher>(collision_configuration.get());
  broadphase = std::make_unique<btDbvtBroadphase>();
  solver = std::make_unique<btSequentialImpulseConstraintSolver>();
  world = std::make_unique<btDiscreteDynamicsWorld>(dispatcher.get(), broadphase.get(), solver.get(),
                                                    collision_configuration.get());
  world->setGravity(btVector3(0.0, 0.0, 0.0));

  bodies.resize(scene.bodies.size());
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    Body& body = bodies[i];
    body.spec = &scene.bodies[i];
    body.axis = motion_axis(body.spec->motion, dimension);
    body.free = body.spec->motion.type == MotionType::FreeRotation;
    if (body.free) add_free(body);
    else add_kinematic(body);
    states.push_back(prescribed_state(body.spec->motion, dimension, 0.0));
  }
}

void RigidWorld::Impl::add_kinematic(Body& body) {
  body.motion_state = std::make_unique<PrescribedMotionState>(body.spec->motion, dimension);
  btRigidBody::btRigidBodyConstructionInfo info(0.0, body.motion_state.get(), &shape, btVector3(0.0, 0.0, 0.0));
  body.rigid_body = std::make_unique<btRigidBody>(info);
  // Kinematic, not static: Bullet takes its pose from the motion state every step.
  body.rigid_body->setCollisionFlags(btCollisionObject::CF_KINEMATIC_OBJECT);
  world->addRigidBody(body.rigid_body.get(), kBodyGroup, kCollidesWithNothing);
  body.rigid_body->setActivationState(DISABLE_DEACTIVATION);
}

void RigidWorld::Impl::add_free(Body& body) {
  const MotionSpec& motion = body.spec->motion;
  body.local_frame = frame_with_z_along(body.axis);
  body.free_angle = motion.angle;

  const Real inertia = motion.inertia;
  btRigidBody::btRigidBodyConstructionInfo info(1.0, nullptr, &shape, btVector3(inertia, inertia, inertia));
  info.m_startWorldTransform.setBasis(to_bullet(axis_rotation(body.axis, motion.angle)) * body.local_frame);
  info.m_startWorldTransform.setOrigin(to_bullet(motion.center));
  info.m_linearDamping = 0.0;
  info.m_angularDamping = 0.0;
  info.m_additionalDamping = false;
  info.m_linearSleepingThreshold = 0.0;
  info.m_angularSleepingThreshold = 0.0;
  body.rigid_body = std::make_unique<btRigidBody>(info);
  // No gyroscopic term (Bullet >= 2.83 turns the implicit one on by default); with equal moments
  // it would vanish anyway, and the hinge keeps the rotation on the axis.
  body.rigid_body->setFlags(body.rigid_body->getFlags() &
                            ~(BT_ENABLE_GYROSCOPIC_FORCE_EXPLICIT | BT_ENABLE_GYROSCOPIC_FORCE_IMPLICIT_WORLD |
                              BT_ENABLE_GYROSCOPIC_FORCE_IMPLICIT_BODY));
  body.rigid_body->setAngularVelocity(to_bullet(motion.omega * body.axis));
  world->addRigidBody(body.rigid_body.get(), kBodyGroup, kCollidesWithNothing);
  body.rigid_body->setActivationState(DISABLE_DEACTIVATION);

  // The hinge to the world (Bullet's fixed body) through the centre of mass along local z.
  body.hinge = std::make_unique<btHingeConstraint>(*body.rigid_body, btVector3(0.0, 0.0, 0.0), btVector3(0.0, 0.0, 1.0));
  world->addConstraint(body.hinge.get(), true);
}

RigidWorld::Impl::~Impl() {
  // Bullet's world refers to the bodies and constraints it holds: take them out first.
  for (Body& body : bodies) {
    if (body.hinge) world->removeConstraint(body.hinge.get());
    if (body.rigid_body) world->removeRigidBody(body.rigid_body.get());
  }
}

RigidWorld::RigidWorld(const Scene& scene) : impl_(std::make_unique<Impl>(scene)) {}
RigidWorld::~RigidWorld() = default;

void RigidWorld::advance(Real t, Real dt, const std::vector<BodyLoad>& loads) {
  Impl& w = *impl_;
  if (!(dt > 0.0) || !std::isfinite(dt)) throw std::invalid_argument("RigidWorld::advance: dt must be positive");
  if (!loads.empty() && loads.size() != w.bodies.size()) {
    throw std::invalid_argument("RigidWorld::advance: one load per body (or none) expected");
  }
  const Real t_next = t + dt;

  for (std::size_t i = 0; i < w.bodies.size(); ++i) {
    Impl::Body& body = w.bodies[i];
    if (!body.free) {
      body.motion_state->set_time(t_next);
      continue;
    }
    const MotionSpec& motion = body.spec->motion;
    const Real axial_torque = motion.torque + (loads.empty() ? 0.0 : dot(loads[i].torque, body.axis));
    const Real rate_now = dot(from_bullet(body.rigid_body->getAngularVelocity()), body.axis);
    const Real rate_next = rate_now + axial_torque * dt / motion.inertia;
    // btTransformUtil::integrateTransform clamps the turn per step at pi/4 (ANGULAR_MOTION_THRESHOLD)
    // and Bullet's pose would then lag the angle: refuse rather than be clamped. (The pi/2 rate
    // clamp of btRigidBody::integrateVelocities is not on this path in Bullet 3.24.)
    if (!(std::abs(rate_next) * dt < 0.25 * std::numbers::pi)) {
      std::ostringstream message;
      message << "body " << body.spec->name << ": turns by " << rate_next * dt
              << " rad in one step (|omega| dt must stay below pi/4 for Bullet)";
      throw NumericalError(message.str());
    }
    body.rigid_body->applyTorque(to_bullet(axial_torque * body.axis));
  }

  // maxSubSteps = 0: Bullet's variable time step, exactly one internal step of dt and no motion
  // state interpolation (btDiscreteDynamicsWorld::stepSimulation).
  const int substeps = w.world->stepSimulation(dt, 0);
  if (substeps != 1) {
    std::ostringstream message;
    message << "Bullet took " << substeps << " steps for dt = " << dt << " s (one expected)";
    throw NumericalError(message.str());
  }

  for (std::size_t i = 0; i < w.bodies.size(); ++i) {
    Impl::Body& body = w.bodies[i];
    const MotionSpec& motion = body.spec->motion;
    if (!body.free) {
      w.states[i] = prescribed_state(motion, w.dimension, t_next);
      continue;
    }
    const Real rate = dot(from_bullet(body.rigid_body->getAngularVelocity()), body.axis);
    body.free_angle += rate * dt;
    BodyState& state = w.states[i];
    state.reference_center = motion.center;
    state.center = motion.center;  // the hinge holds the centre
    state.velocity = {0.0, 0.0, 0.0};
    state.rotation = axis_rotation(body.axis, body.free_angle);
    state.angular_velocity = rate * body.axis;
    state.angle = body.free_angle;
  }
  w.time = t_next;
}

namespace {
std::vector<Real> bullet_pose(const btRigidBody& body) {
  const btTransform& t = body.getWorldTransform();
  std::vector<Real> out;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) out.push_back(t.getBasis()[r][c]);
  for (int a = 0; a < 3; ++a) out.push_back(t.getOrigin()[a]);
  for (int a = 0; a < 3; ++a) out.push_back(body.getLinearVelocity()[a]);
  for (int a = 0; a < 3; ++a) out.push_back(body.getAngularVelocity()[a]);
  return out;
}
void set_bullet_pose(btRigidBody& body, const std::vector<Real>& v) {
  btMatrix3x3 basis(v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8]);
  const btTransform t(basis, btVector3(v[9], v[10], v[11]));
  body.setWorldTransform(t);
  body.setInterpolationWorldTransform(t);
  body.setLinearVelocity(btVector3(v[12], v[13], v[14]));
  body.setAngularVelocity(btVector3(v[15], v[16], v[17]));
  body.setInterpolationLinearVelocity(btVector3(v[12], v[13], v[14]));
  body.setInterpolationAngularVelocity(btVector3(v[15], v[16], v[17]));
  body.clearForces();
}
}  // namespace

void RigidWorld::save_state(StateArchive& archive, const std::string& prefix) const {
  const Impl& w = *impl_;
  archive.put(prefix + "time", w.time);
  std::vector<Real> states;
  for (const BodyState& s : w.states) {
    const auto v = flatten(s);
    states.insert(states.end(), v.begin(), v.end());
  }
  archive.put(prefix + "states", states);
  for (std::size_t i = 0; i < w.bodies.size(); ++i) {
    if (!w.bodies[i].free) continue;
    const std::string key = prefix + "free_" + std::to_string(i) + "/";
    archive.put(key + "angle", w.bodies[i].free_angle);
    archive.put(key + "bullet", bullet_pose(*w.bodies[i].rigid_body));
  }
}

void RigidWorld::restore_state(const StateArchive& archive, const std::string& prefix) {
  Impl& w = *impl_;
  w.time = archive.real(prefix + "time");
  const auto& states = archive.array<Real>(prefix + "states", kBodyStateValues * w.bodies.size());
  for (std::size_t i = 0; i < w.bodies.size(); ++i) {
    w.states[i] = unflatten_body_state(states.data() + kBodyStateValues * i);
    Impl::Body& body = w.bodies[i];
    if (!body.free) {
      body.motion_state->set_time(w.time);
      continue;
    }
    const std::string key = prefix + "free_" + std::to_string(i) + "/";
    body.free_angle = archive.real(key + "angle");
    set_bullet_pose(*body.rigid_body, archive.array<Real>(key + "bullet", 18));
  }
}

const std::vector<BodyState>& RigidWorld::states() const { return impl_->states; }

Real RigidWorld::time() const { return impl_->time; }

BodyState RigidWorld::bullet_state(std::size_t index) const {
  const Impl::Body& body = impl_->bodies.at(index);
  const btTransform& pose = body.rigid_body->getWorldTransform();
  BodyState state;
  state.reference_center = body.spec->motion.center;
  state.center = from_bullet(pose.getOrigin());
  state.rotation = from_bullet(pose.getBasis() * body.local_frame.transpose());
  state.velocity = from_bullet(body.rigid_body->getLinearVelocity());
  state.angular_velocity = from_bullet(body.rigid_body->getAngularVelocity());
  return state;
}

std::vector<std::string> RigidWorld::describe() const {
  std::vector<std::string> lines;
  for (const Impl::Body& body : impl_->bodies)
    lines.push_back(body.spec->name + ": " + ringflow::describe(body.spec->motion, impl_->dimension) +
                    (body.free ? " (dynamic Bullet body on a hinge)" : " (kinematic Bullet body)"));
  return lines;
}

std::unique_ptr<BodyDynamics> make_rigid_world(const Scene& scene) {
  if (scene.bodies.empty()) return nullptr;
  return std::make_unique<RigidWorld>(scene);
}

}  // namespace ringflow
