// cellmate/cells/people_safety.cpp — see people_safety.hpp.
#include "cellmate/cells/people_safety.hpp"

#include <algorithm>
#include <cmath>

namespace cellmate::cells {

const char* to_string(PeopleSource s) noexcept { return s == PeopleSource::kOracle ? "oracle" : "perceived"; }

const char* to_string(PeopleSafetyReason r) noexcept {
  switch (r) {
    case PeopleSafetyReason::kNone:
      return "none";
    case PeopleSafetyReason::kLearningBackground:
      return "learning the background";
    case PeopleSafetyReason::kNoFrame:
      return "no camera frame";
    case PeopleSafetyReason::kStaleFrame:
      return "stale frame";
    case PeopleSafetyReason::kStaleCompanion:
      return "another bound camera's frame is missing or stale";
    case PeopleSafetyReason::kPipelineInvalid:
      return "people pipeline not valid";
    case PeopleSafetyReason::kOracleInvalid:
      return "oracle skeleton not valid";
    case PeopleSafetyReason::kPipelineError:
      return "people pipeline could not be built";
    case PeopleSafetyReason::kMonitor:
      return "ssm monitor";
  }
  return "?";
}

Status validate(const PeopleSafetyParams& p) {
  if (p.source == PeopleSource::kPerceived) {
    if (p.depth_sensors.empty() || int(p.depth_sensors.size()) > perception::kPeopleMaxCameras)
      return make_error(ErrorCode::kInvalidArgument, "people safety: 1 to 4 depth cameras needed");
    if (p.thermal_sensor.empty()) return make_error(ErrorCode::kInvalidArgument, "people safety: no thermal camera");
  }
  if (Status s = perception::validate(p.people); !s) return s;
  if (Status s = perception::PersonTracker::validate(p.tracker); !s) return s;
  if (Status s = perception::validate(p.detector); !s) return s;
  if (Status s = safety::SsmMonitor::validate(p.ssm); !s) return s;
  if (p.background_frames < 1) return make_error(ErrorCode::kInvalidArgument, "people safety: background_frames < 1");
  if (!(p.max_frame_age_s > 0) || !std::isfinite(p.max_frame_age_s))
    return make_error(ErrorCode::kInvalidArgument, "people safety: max_frame_age_s must be > 0");
  if (!(p.box_pad_px >= 0)) return make_error(ErrorCode::kInvalidArgument, "people safety: box_pad_px must be >= 0");
  if (p.rated_speed_m_per_s && !(*p.rated_speed_m_per_s > 0 && std::isfinite(*p.rated_speed_m_per_s)))
    return make_error(ErrorCode::kInvalidArgument, "people safety: rated_speed_m_per_s must be > 0");
  return {};
}

Result<PeopleSafety> PeopleSafety::create(const PeopleSafetyParams& p, std::vector<robot::RobotModel> models) {
  if (Status s = validate(p); !s) return s.error();
  if (models.empty() || int(models.size()) > safety::kSsmMaxRobots)
    return make_error(ErrorCode::kInvalidArgument, "people safety: 1 to 4 robots");
  PeopleSafety ps(p);
  std::vector<safety::SsmRobot> robots;
  for (const robot::RobotModel& m : models) {
    auto sp = safety::build_robot_spheres(m, p.spheres);
    if (!sp) return sp.error();
    robots.push_back({m, *sp});
    ps.world_.emplace_back(*sp);
    robot::KinematicsData kd;
    forward_kinematics(m, JointVector::Zero(m.dof()), kd);
    ps.kd_.push_back(kd);
  }
  auto mon = safety::SsmMonitor::create(p.ssm, std::move(robots));
  if (!mon) return mon.error();
  ps.monitor_.emplace(std::move(*mon));
  auto tr = perception::PersonTracker::create(p.tracker);
  if (!tr) return tr.error();
  ps.tracker_.emplace(std::move(*tr));
  ps.models_ = std::move(models);
  int n_spheres = 0;
  for (const safety::WorldSpheres& w : ps.world_) n_spheres += w.size();
  ps.body_.resize(std::size_t(n_spheres));
  ps.spans_.resize(p.depth_sensors.size());
  ps.centroids_.resize(perception::kMaxPersonDetections);
  ps.held_.resize(perception::kMaxPersonTracks);
  for (Held& h : ps.held_) h.points.resize(kMaxPoints / perception::kMaxPersonTracks);
  ps.cloud_.resize(kMaxPoints);
  return ps;
}

int PeopleSafety::find_image(const hal::CellInputs& in, const std::string& id) const noexcept {
  for (std::size_t i = 0; i < in.images.size(); ++i)
    if (in.images[i].sensor_id == id) return int(i);
  return -1;
}

void PeopleSafety::robot_spheres(const hal::CellInputs& in) noexcept {
  int k = 0;
  for (std::size_t r = 0; r < world_.size(); ++r) {
    const robot::RobotModel& m = models_[r];
    if (r < in.robots.size() && in.robots[r].joints_valid && in.robots[r].q.size() == m.dof() &&
        in.robots[r].q.allFinite()) {
      forward_kinematics(m, in.robots[r].q, kd_[r]);
      world_[r].update(kd_[r]);
    }
    for (int j = 0; j < world_[r].size(); ++j)
      body_[std::size_t(k++)] = {world_[r].centre(j), world_[r].sphere(j).radius_m};
  }
}

bool PeopleSafety::build_pipeline(const hal::CellInputs& in) {
  std::vector<perception::PinholeCamera> cams;
  for (const std::string& id : p_.depth_sensors) {
    const int i = find_image(in, id);
    if (i < 0 || !in.images[std::size_t(i)].valid) return false;
    cams.push_back(perception::camera_from_view(in.images[std::size_t(i)]));
  }
  const int t = find_image(in, p_.thermal_sensor);
  if (t < 0 || !in.images[std::size_t(t)].valid) return false;
  const perception::PinholeCamera tc = perception::camera_from_view(in.images[std::size_t(t)]);
  auto pp = perception::PeoplePipeline::create(std::move(cams), tc, 0, p_.people);
  if (!pp) {
    build_failed_ = true;
    return false;
  }
  pipeline_ = std::move(*pp);
  auto det = perception::SimulatedPersonDetector::create(tc.width, tc.height, p_.detector);
  if (!det) {
    build_failed_ = true;
    return false;
  }
  detector_ = std::move(*det);
  built_ = true;
  return true;
}

void PeopleSafety::oracle_cloud(const hal::TrackedHuman& h) noexcept {
  n_cloud_ = 0;
  auto add = [&](const Vec3& a, const Vec3& b) {
    const double len = (b - a).norm();
    const int n = std::max(1, int(std::ceil(len / 0.05)));
    for (int i = 0; i <= n && n_cloud_ < kMaxPoints; ++i)
      cloud_[std::size_t(n_cloud_++)] = a + (b - a) * (double(i) / n);
  };
  const Vec3 neck = 0.5 * (h.shoulder[0] + h.shoulder[1]);
  add(h.head, neck);
  add(neck, h.pelvis);
  for (int s = 0; s < 2; ++s) {
    add(neck, h.shoulder[s]);
    add(h.shoulder[s], h.elbow[s]);
    add(h.elbow[s], h.wrist[s]);
    add(h.shoulder[s], h.pelvis);
  }
}

void PeopleSafety::perceive(const hal::CellInputs& in, const FrameTruth& truth) {
  if (p_.source == PeopleSource::kOracle) return;
  const int d0 = find_image(in, p_.depth_sensors.front());
  if (d0 < 0) return;
  const hal::ImageView& v0 = in.images[std::size_t(d0)];
  if (!v0.valid || v0.stamp_s <= last_depth_stamp_) return;  // not a new frame of the fused camera
  last_depth_stamp_ = v0.stamp_s;
  if (!built_) {
    if (build_failed_ || !build_pipeline(in)) return;
  }
  robot_spheres(in);
  const std::span<const perception::BodySphere> body(body_.data(), body_.size());
  for (std::size_t c = 0; c < p_.depth_sensors.size(); ++c) {
    const int i = find_image(in, p_.depth_sensors[c]);
    spans_[c] = i < 0 ? perception::DepthSpan{} : perception::depth_span(in.images[std::size_t(i)]);
  }
  if (!pipeline_.ready()) {
    for (std::size_t c = 0; c < spans_.size(); ++c)
      if (!spans_[c].empty()) (void)pipeline_.add_background_frame(int(c), spans_[c], body);
    if (++bg_frames_ >= p_.background_frames && !pipeline_.finish_background()) build_failed_ = true;
    return;
  }
  // Every other bound camera's newest frame valid and at most max_frame_age_s behind the fused one (see the header).
  const auto behind = [&](const std::string& id) {
    const int i = find_image(in, id);
    return i < 0 || !in.images[std::size_t(i)].valid ||
           !(v0.stamp_s - in.images[std::size_t(i)].stamp_s <= p_.max_frame_age_s);
  };
  companion_stale_ = behind(p_.thermal_sensor);
  for (std::size_t c = 1; c < p_.depth_sensors.size(); ++c)
    companion_stale_ = companion_stale_ || behind(p_.depth_sensors[c]);
  // The detector's boxes (simulated on the true box; see the header).
  const int t = find_image(in, p_.thermal_sensor);
  perception::ThermalSpan ts;
  if (t >= 0 && in.images[std::size_t(t)].valid && in.images[std::size_t(t)].data &&
      in.images[std::size_t(t)].encoding == hal::ImageEncoding::kTemperature32F) {
    const hal::ImageView& tv = in.images[std::size_t(t)];
    ts = {static_cast<const float*>(tv.data), tv.width, tv.height};
  }
  perception::PeopleFrame f;
  f.depth = std::span<const perception::DepthSpan>(spans_.data(), spans_.size());
  f.thermal = ts;
  f.robot = body;
  int n_boxes = 0;
  if (p_.simulated_detector && truth.known) {
    perception::PersonBox tb;
    const bool any =
        !truth.thermal_box_points.empty() && perception::box_of_points(pipeline_.thermal_map().thermal_camera(),
                                                                       truth.thermal_box_points, p_.box_pad_px, tb);
    detector_.set_truth(any ? std::span<const perception::PersonBox>(&tb, 1)
                            : std::span<const perception::PersonBox>{});
    n_boxes = detector_.detect(cv::Mat(), std::span<perception::PersonBox>(boxes_.data(), boxes_.size()));
    f.boxes = std::span<const perception::PersonBox>(boxes_.data(), std::size_t(n_boxes));
    f.boxes_valid = true;
  } else {
    f.boxes_valid = false;
  }
  pipeline_valid_ = pipeline_.step(f);
  last_frame_stamp_ = v0.stamp_s;
  ++frames_;
  n_cloud_ = n_people_ = n_coasting_ = 0;
  if (!pipeline_valid_) return;
  // The tracker on the people's centroids.
  const std::span<const perception::Person> people = pipeline_.people();
  const int nd = std::min<int>(int(people.size()), perception::kMaxPersonDetections);
  for (int i = 0; i < nd; ++i) centroids_[std::size_t(i)] = people[std::size_t(i)].centroid;
  perception::PersonTrackerReport rep;
  tracker_->step(v0.stamp_s, std::span<const Vec3>(centroids_.data(), std::size_t(nd)), rep);
  // This frame's people, then the coasting tracks' held points.
  const std::span<const Vec3> pts = pipeline_.people_points();
  n_cloud_ = std::min<int>(int(pts.size()), kMaxPoints);
  std::copy(pts.begin(), pts.begin() + n_cloud_, cloud_.begin());
  n_people_ = int(people.size());
  const std::span<const perception::PersonTrack> tracks = tracker_->tracks();
  // Refresh the held points of every track that took a detection; drop the slots of dead tracks.
  for (Held& h : held_) {
    bool alive = false;
    for (const perception::PersonTrack& tr : tracks) alive = alive || tr.id == h.id;
    if (!alive) h.id = 0, h.n = 0;
  }
  for (const perception::PersonTrack& tr : tracks) {
    if (tr.detection < 0 || tr.detection >= nd) continue;
    Held* slot = nullptr;
    for (Held& h : held_)
      if (h.id == tr.id) slot = &h;
    for (Held& h : held_)
      if (!slot && h.id == 0) slot = &h;
    if (!slot) continue;
    const perception::Person& p = people[std::size_t(tr.detection)];
    slot->id = tr.id;
    slot->stamp_s = v0.stamp_s;
    slot->n = std::min<int>(p.point_count, int(slot->points.size()));
    for (int k = 0; k < slot->n; ++k) slot->points[std::size_t(k)] = pts[std::size_t(p.first + k)];
  }
  if (!p_.coast) return;
  for (const perception::PersonTrack& tr : tracks) {
    if (!tr.confirmed || tr.detection >= 0) continue;
    for (const Held& h : held_) {
      if (h.id != tr.id || h.n == 0) continue;
      const Vec3 shift = tr.velocity_m_per_s * (v0.stamp_s - h.stamp_s);
      for (int k = 0; k < h.n && n_cloud_ < kMaxPoints; ++k)
        cloud_[std::size_t(n_cloud_++)] = h.points[std::size_t(k)] + shift;
      ++n_coasting_;
    }
  }
}

void PeopleSafety::step(const hal::CellInputs& in, Output& out) noexcept {
  const int nr = monitor_->num_robots();
  PeopleSafetyReason cloud_reason = PeopleSafetyReason::kNone;
  double stamp = last_frame_stamp_;
  if (p_.source == PeopleSource::kOracle) {
    const hal::TrackedHuman& h = in.human;
    bool finite = h.head.allFinite() && h.pelvis.allFinite();
    for (int s = 0; s < 2; ++s)
      finite = finite && h.shoulder[s].allFinite() && h.elbow[s].allFinite() && h.wrist[s].allFinite();
    if (!h.valid || !finite || !std::isfinite(h.stamp_s)) {
      cloud_reason = PeopleSafetyReason::kOracleInvalid;
    } else {
      oracle_cloud(h);
      n_people_ = 1;
      stamp = h.stamp_s;
    }
  } else if (build_failed_) {
    cloud_reason = PeopleSafetyReason::kPipelineError;
  } else if (!built_) {
    cloud_reason = PeopleSafetyReason::kNoFrame;
  } else if (!pipeline_.ready()) {
    cloud_reason = PeopleSafetyReason::kLearningBackground;
  } else if (frames_ == 0) {
    cloud_reason = PeopleSafetyReason::kNoFrame;
  } else if (companion_stale_) {
    cloud_reason = PeopleSafetyReason::kStaleCompanion;
  } else if (!pipeline_valid_) {
    cloud_reason = PeopleSafetyReason::kPipelineInvalid;
  }
  if (cloud_reason == PeopleSafetyReason::kNone && !(in.time_s - stamp <= p_.max_frame_age_s))
    cloud_reason = PeopleSafetyReason::kStaleFrame;
  out.people = n_people_ + n_coasting_;
  out.coasting = n_coasting_;
  out.frame_stamp_s = stamp;
  if (cloud_reason != PeopleSafetyReason::kNone) {
    for (int r = 0; r < nr; ++r) {
      RobotResult& rr = out.robots[std::size_t(r)];
      rr.k = 0.0;
      rr.reason = cloud_reason;
      rr.sample.present = true;
      rr.sample.stamp_s = in.time_s;
      rr.sample.speed_factor = 0.0;
      rr.sample.distance_m = std::numeric_limits<double>::quiet_NaN();
      rr.sample.protective_m = 0.0;
      rr.sample.reason = safety::SsmReason::kStalePoints;  // "no usable cloud": the supervisor's SSM fault
      estimate_[std::size_t(r)].valid = false;
    }
    return;
  }
  safety::SsmMonitor::Input min;
  min.time_s = in.time_s;
  min.points = std::span<const Vec3>(cloud_.data(), std::size_t(n_cloud_));
  min.points_stamp_s = stamp;
  for (int r = 0; r < nr; ++r) {
    safety::SsmMonitor::RobotInput& ri = min.robots[std::size_t(r)];
    if (std::size_t(r) < in.robots.size()) {
      ri.valid = in.robots[std::size_t(r)].joints_valid;
      ri.q = in.robots[std::size_t(r)].q;  // fixed-capacity JointVector: a copy, no allocation
      ri.dq = in.robots[std::size_t(r)].dq;
    } else {
      ri.valid = false;
    }
    ri.human = estimate_[std::size_t(r)];
    ri.rated_speed_m_per_s = p_.rated_speed_m_per_s;
  }
  monitor_->step(min, ssm_out_);
  const std::span<const perception::PersonTrack> tracks =
      p_.source == PeopleSource::kPerceived ? tracker_->tracks() : std::span<const perception::PersonTrack>{};
  for (int r = 0; r < nr; ++r) {
    const safety::SsmMonitor::RobotOutput& o = ssm_out_.robots[std::size_t(r)];
    RobotResult& rr = out.robots[std::size_t(r)];
    rr.ssm = o;
    rr.k = std::isfinite(o.speed_factor) ? std::clamp(o.speed_factor, 0.0, 1.0) : 0.0;
    const bool fault = o.reason != safety::SsmReason::kNone && o.reason != safety::SsmReason::kNoHuman &&
                       o.reason != safety::SsmReason::kProtectiveDistance &&
                       o.reason != safety::SsmReason::kSharedFactor;
    if (fault) rr.k = 0.0;
    rr.reason = fault ? PeopleSafetyReason::kMonitor : PeopleSafetyReason::kNone;
    rr.sample = safety::from_ssm(o, stamp);
    // The next cycle's estimate: this P_H with the nearest confirmed track's velocity.
    safety::SsmMonitor::HumanEstimate& e = estimate_[std::size_t(r)];
    e.valid = false;
    if (o.pair.found && o.pair.all_finite) {
      double best = 1e9;
      for (const perception::PersonTrack& tr : tracks) {
        if (!tr.confirmed) continue;
        const double dd = (tr.position_m - o.pair.human_point).norm();
        if (dd < best) best = dd, e.velocity_m_per_s = tr.velocity_m_per_s;
      }
      if (best < 1.0 && e.velocity_m_per_s.allFinite()) e.valid = true, e.position_m = o.pair.human_point;
    }
  }
}

}  // namespace cellmate::cells
