// tests/cells/test_box_filling_cell.cpp — the box-filling cell's transitions with synthetic inputs (issue 18 §3), in
// milliseconds instead of the 1–4 min simulator runs of tests/cells/box_filling_*.sh. The cell is the one
// scenarios/box_filling.yaml builds; the rig (box_filling_rig.hpp) renders its cameras' frames and moves a kinematic
// arm after its desired pose. Assertions are on the public interface: events, task_state, metrics(), done(),
// failure(), and a few phase names (BoxFillingCell::to_string).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "box_filling_rig.hpp"

namespace cellmate::cells {
namespace {

using testing::Rig;

// The co-worker as the tracker reports them: standing at the bench's far side (+y), one wrist at `wrist`.
void set_human(Rig& rig, const Vec3& wrist) {
  hal::TrackedHuman& h = rig.in.human;
  h.valid = true;
  h.head = Vec3(0.47, 1.05, 1.60), h.pelvis = Vec3(0.47, 1.05, 1.00);
  h.shoulder[0] = Vec3(0.30, 1.0, 1.40), h.shoulder[1] = Vec3(0.64, 1.0, 1.40);
  h.elbow[0] = Vec3(0.30, 0.95, 1.15), h.elbow[1] = Vec3(0.64, 0.9, 1.15);
  h.wrist[0] = Vec3(0.30, 0.95, 0.90), h.wrist[1] = wrist;
}

// Seed 000 §3.5's cycle, which scenario.box_filling_short and CellFactory.BoxFillingStepAllocatesNothingOverARun run
// in the simulator: the marker locked, an item seen at the pick point, Alg. 1's room check, the pick, the place on
// Alg. 1's start and û, the release; step() allocates nothing over the whole cycle.
TEST(BoxFillingCell, FullCycleFromConveyorToBoxWithoutAllocating) {
  Rig rig;
  ASSERT_TRUE(rig.run_until_event("item 1 placed", 40.0)) << rig.event_log();
  rig.run_until([](const Rig& r) { return r.phase() == "locate conveyor"; }, 10.0);
  EXPECT_EQ(rig.metric("items_placed_by_robot"), 1.0);
  EXPECT_EQ(rig.metric("empty_grasps"), 0.0);
  EXPECT_EQ(rig.metric("force_aborts"), 0.0);
  EXPECT_EQ(rig.metric("pauses"), 0.0);
  // The contacts were the expected ones: 3 N on the belt and the floor, the place's 10 N push (per axis, at 45°).
  EXPECT_GT(rig.metric("max_contact_force"), 3.0);
  EXPECT_LT(rig.metric("max_contact_force"), rig.params.abort_force_N);
  EXPECT_TRUE(rig.has_event("conveyor marker: grasp at (0.470, -0.50")) << rig.event_log();
  EXPECT_TRUE(rig.has_event("place: goal")) << rig.event_log();
  // The item left the gripper inside the box (the rig's own account), against Alg. 1's corner.
  EXPECT_EQ(rig.items_released_in_box, 1);
  ASSERT_EQ(rig.box_items.size(), 1u);
  EXPECT_LT(rig.box_items[0].x(), -0.05);
  EXPECT_FALSE(rig.cell->failure() != nullptr) << rig.cell->failure();
  EXPECT_TRUE(Rig::in_order(rig.task_states, {"pick from conveyor", "move to start pose", "place", "retreat"}))
      << Rig::join(rig.task_states);
  EXPECT_TRUE(Rig::in_order(
      rig.phases, {"locate conveyor", "approach pick", "descend to the conveyor", "grasp", "lift", "move to start pose",
                   "descend into the box", "place (slide along u)", "release", "retreat", "locate conveyor"}))
      << Rig::join(rig.phases);
  EXPECT_GT(rig.steps, 20000);
  EXPECT_EQ(rig.step_allocations, 0);
}

// A stale wrench pauses any motion (the contact guard would be blind), a fresh one resumes (scenario
// box_filling_faults' wrench dropout).
TEST(BoxFillingCell, StaleWrenchPausesAndFreshResumes) {
  Rig rig;
  ASSERT_TRUE(rig.run_until_event("conveyor marker: grasp at", 10.0)) << rig.event_log();
  rig.run_for(0.3);  // on the way to the belt
  rig.wrench_fresh = false;
  ASSERT_TRUE(rig.run_until_event("pause in", 0.1)) << rig.event_log();
  EXPECT_TRUE(rig.has_event("external wrench stale or invalid")) << rig.event_log();
  EXPECT_EQ(rig.task_state(), "paused");
  const Vec3 held_at = rig.tcp().translation();
  rig.run_for(0.5);
  EXPECT_EQ(rig.task_state(), "paused");
  EXPECT_LT((rig.tcp().translation() - held_at).norm(), 2e-3);  // the arm holds where it paused
  rig.wrench_fresh = true;
  ASSERT_TRUE(rig.run_until_event("resume", 0.1)) << rig.event_log();
  EXPECT_NE(rig.task_state(), "paused");
  EXPECT_EQ(rig.metric("pauses"), 1.0);
  EXPECT_NEAR(rig.metric("time_paused"), 0.5, 0.1);
  ASSERT_TRUE(rig.run_until([](const Rig& r) { return r.held; }, 15.0)) << rig.event_log();  // and the cell goes on
}

// No depth stream bound, or no frame ever: failure() says which (a run summary's reason, scenario checks of
// `cellmate run`); a camera that stops while the cell waits for the box: "camera frames stale", resumed by new
// frames (box_filling_faults' frozen camera).
TEST(BoxFillingCell, MissingDepthStreamIsTheFailure) {
  Rig rig({}, Rig::Streams::kNoDepthStream);
  rig.run_for(0.2);
  ASSERT_NE(rig.cell->failure(), nullptr);
  EXPECT_NE(std::string(rig.cell->failure()).find("no image stream for the box depth camera"), std::string::npos)
      << rig.cell->failure();
}

TEST(BoxFillingCell, DepthFrameThatNeverArrivesIsTheFailureAndNothingIsPicked) {
  Rig rig({}, Rig::Streams::kDepthNeverArrives);
  rig.run_for(3.0);
  ASSERT_NE(rig.cell->failure(), nullptr);
  EXPECT_NE(std::string(rig.cell->failure()).find("no frame from the box depth camera ever arrived"), std::string::npos)
      << rig.cell->failure();
  EXPECT_FALSE(rig.has_event("conveyor marker: grasp at")) << rig.event_log();  // no item seen: no pick
  EXPECT_EQ(rig.phase(), "locate conveyor");
}

// people_source perceived (the default) with people cameras that never deliver (the rig renders none): the arm is
// stopped from the first step with the reason, never at k = 1 (issue 21 §4), and the run is not a success.
TEST(BoxFillingCell, PerceivedPeopleWithoutTheirFramesStopTheArmAndSayWhy) {
  Rig rig([](BoxFillingParams& p) {
    p.people_source = PeopleSource::kPerceived;
    p.people_depth_sensor = "people_depth";
    p.people_thermal_sensor = "people_thermal";
  });
  const Vec3 tcp0 = rig.tcp().translation();
  rig.run_for(3.0);
  EXPECT_TRUE(rig.has_event("people: no camera frame")) << rig.event_log();
  EXPECT_FALSE(rig.has_event("resuming")) << rig.event_log();
  EXPECT_LT((rig.tcp().translation() - tcp0).norm(), 0.01);  // held where it started (impedance hold: millimetres)
  EXPECT_GT(rig.metric("time_people_unknown"), 2.9);
  EXPECT_EQ(rig.metric("people_perceived"), 1.0);
  ASSERT_NE(rig.cell->failure(), nullptr);
  EXPECT_NE(std::string(rig.cell->failure()).find("people pipeline never learned its background"), std::string::npos)
      << rig.cell->failure();
  EXPECT_EQ(rig.step_allocations, 0);
}

TEST(BoxFillingCell, StaleCameraFramesPauseBeforeThePlaceAndNewFramesResume) {
  Rig rig;
  ASSERT_TRUE(rig.run_until([](const Rig& r) { return r.held; }, 15.0)) << rig.event_log();
  rig.depth_frames = false;  // the camera freezes as the item is grasped
  ASSERT_TRUE(rig.run_until_event("pause in", 5.0)) << rig.event_log();
  EXPECT_TRUE(rig.has_event("camera frames stale")) << rig.event_log();
  EXPECT_EQ(rig.task_state(), "paused");
  EXPECT_FALSE(rig.has_event("place: goal"));  // Alg. 1 did not run on the old frame
  rig.run_for(1.0);
  rig.depth_frames = true;
  ASSERT_TRUE(rig.run_until_event("resume", 1.0)) << rig.event_log();
  ASSERT_TRUE(rig.run_until_event("place: goal", 10.0)) << rig.event_log();  // Alg. 1 on a fresh frame
}

// The co-worker's hand coming to the box while the arm sets off for it: the arm yields (out of the box, beside
// it), and goes back in only after the hands have been away for yield_clear_s (scenario box_filling_short's spares).
TEST(BoxFillingCell, YieldsToAHandAtTheBoxAndResumesWhenItHasLeft) {
  Rig rig;
  set_human(rig, Vec3(0.47, 1.0, 0.9));  // tracked, hands at the sides
  ASSERT_TRUE(rig.run_until_event("place: goal", 20.0)) << rig.event_log();
  const Vec3 box = rig.world_T_box.translation();
  set_human(rig, box + Vec3(0.0, 0.30, 0.15));  // reaching for the box from the co-worker's side
  ASSERT_TRUE(rig.run_until_event("yielding", 0.5)) << rig.event_log();
  EXPECT_EQ(rig.phase(), "yield to the co-worker");
  EXPECT_EQ(rig.task_state(), "yield to the co-worker");
  rig.run_for(2.0);
  EXPECT_EQ(rig.phase(), "yield to the co-worker");  // still there while the hand is
  EXPECT_FALSE(rig.inside_box(rig.tcp().translation()) && rig.tcp().translation().z() < box.z() + 0.2);
  set_human(rig, Vec3(0.47, 1.0, 0.9));
  const double left = rig.time();
  ASSERT_TRUE(rig.run_until_event("hands away from the box: resuming", 6.0)) << rig.event_log();
  EXPECT_GE(rig.time() - left, rig.params.yield_clear_s - 0.01);
  ASSERT_TRUE(rig.run_until_event("place: goal", 10.0)) << rig.event_log();  // back to the box, planned again
  EXPECT_EQ(rig.metric("yields_to_coworker"), 1.0);
  EXPECT_EQ(rig.step_allocations, 0);
}

// A sustained overload in a contact phase: stop, back off, redo the phase (scenario box_filling_overload). The load
// is sideways (a pad caught on a fixture): a load along the descent would be the contact motion's own 3 N stop.
TEST(BoxFillingCell, OverloadOnTheBeltBacksOffAndRetriesThePick) {
  Rig rig;
  const Vec3 pick = rig.item_at_stop;
  bool injected = false;
  rig.before_step = [&](Rig& r) {
    const Vec3 p = r.tcp().translation();
    const bool low = (p.head<2>() - pick.head<2>()).norm() < 0.02 && p.z() < pick.z() + 0.045;
    r.injected_wrench.setZero();
    if (low && !r.has_event("backing off")) r.injected_wrench[0] = 60.0, injected = true;
  };
  ASSERT_TRUE(rig.run_until_event("backing off", 15.0)) << rig.event_log();
  EXPECT_TRUE(injected);
  EXPECT_TRUE(rig.has_event("in 'descend to the conveyor'")) << rig.event_log();
  rig.tick();
  EXPECT_EQ(rig.phase(), "back off");
  ASSERT_TRUE(rig.run_until([](const Rig& r) { return r.held; }, 15.0)) << rig.event_log();  // the pick again
  ASSERT_TRUE(rig.run_until_event("place: goal", 10.0)) << rig.event_log();
  EXPECT_EQ(rig.metric("force_aborts"), 1.0);
  EXPECT_EQ(rig.metric("placements_failed"), 0.0);
}

// The same in the slide along û (scenario box_filling_overload: there the limit is lowered to 5 N): a sustained
// 60 N load across the slide → back off with the shell still held, and Alg. 1 plans the place again.
TEST(BoxFillingCell, OverloadInTheSlideBacksOffAndPlansThePlaceAgain) {
  Rig rig;
  rig.before_step = [](Rig& r) {
    r.injected_wrench.setZero();
    if (r.phase() == "place (slide along u)" && !r.has_event("backing off")) r.injected_wrench[2] = 60.0;
  };
  ASSERT_TRUE(rig.run_until_event("backing off", 30.0)) << rig.event_log();
  EXPECT_TRUE(rig.has_event("in 'place (slide along u)' (limit 40 N)")) << rig.event_log();
  EXPECT_TRUE(rig.held);  // the shell stays in the gripper
  const double aborted = rig.time();
  ASSERT_TRUE(rig.run_until_event("place: goal", 10.0)) << rig.event_log();
  EXPECT_EQ(rig.count_events("place: goal"), 2);
  EXPECT_GT(rig.event_time("place: goal", aborted), aborted);
  ASSERT_TRUE(rig.run_until_event("item 1 placed", 20.0)) << rig.event_log();  // the retried place succeeds
  EXPECT_EQ(rig.metric("force_aborts"), 1.0);
  EXPECT_EQ(rig.items_released_in_box, 1);
}

// Overloads every time the held item goes down into the box: max_retries back-offs, then "giving up", and with a
// set_aside spot the item is put down there (scenario box_filling_set_aside).
TEST(BoxFillingCell, RepeatedOverloadInTheBoxGivesUpAndSetsTheItemAside) {
  const Vec3 aside(0.45, 0.05, 0.75);
  Rig rig([&](BoxFillingParams& p) { p.set_aside = aside; });
  rig.refill_after_s = -1;  // one item only
  rig.before_step = [](Rig& r) {
    const Vec3 p = r.tcp().translation();
    r.injected_wrench.setZero();
    if (r.held && r.inside_box(p) && p.z() < r.table_z + 0.07) r.injected_wrench[0] = 60.0;  // sideways, as above
  };
  ASSERT_TRUE(rig.run_until_event("giving up", 60.0)) << rig.event_log();
  EXPECT_EQ(rig.count_events("backing off"), rig.params.max_retries + 1) << rig.event_log();
  EXPECT_TRUE(rig.has_event("in 'descend into the box'")) << rig.event_log();
  EXPECT_TRUE(rig.has_event("setting the item aside at (0.450, 0.050, 0.750)")) << rig.event_log();
  ASSERT_TRUE(rig.run_until_event("item set aside (1 so far)", 20.0)) << rig.event_log();
  EXPECT_FALSE(rig.held);
  EXPECT_EQ(rig.items_set_down_elsewhere, 1);
  EXPECT_EQ(rig.items_released_in_box, 0);
  rig.run_until([](const Rig& r) { return r.phase() == "locate conveyor"; }, 10.0);
  EXPECT_EQ(rig.phase(), "locate conveyor");
  EXPECT_EQ(rig.metric("items_set_aside"), 1.0);
  EXPECT_EQ(rig.metric("placements_failed"), 1.0);
  EXPECT_EQ(rig.metric("force_aborts"), double(rig.params.max_retries + 1));
  EXPECT_EQ(rig.metric("items_placed_by_robot"), 0.0);
  EXPECT_EQ(rig.step_allocations, 0);
}

// The item slips out while carried: the fingers close past grasp_min_width_m, the cell says so and picks again
// (scenario box_filling_slip).
TEST(BoxFillingCell, SlipWhileCarryingGoesBackToThePick) {
  Rig rig;
  ASSERT_TRUE(rig.run_until_event("place: goal", 20.0)) << rig.event_log();
  rig.run_for(0.3);
  rig.drop_held_item();
  ASSERT_TRUE(rig.run_until_event("item slipped out of the gripper", 1.0)) << rig.event_log();
  EXPECT_TRUE(rig.has_event("re-picking"));
  EXPECT_EQ(rig.metric("slips"), 1.0);
  const double slipped = rig.time();
  ASSERT_TRUE(rig.run_until([](const Rig& r) { return r.held; }, 20.0)) << rig.event_log();  // picked again
  EXPECT_GE(rig.count_events("conveyor marker: grasp at"), 2);
  EXPECT_GT(rig.event_time("conveyor marker: grasp at", slipped), slipped);
  EXPECT_EQ(rig.items_released_in_box, 0);  // the slipped shell did not count as placed
  EXPECT_EQ(rig.metric("items_placed_by_robot"), 0.0);
}

// The gripper closes on nothing (the image shows an item the pads do not find): open, back off, retry.
TEST(BoxFillingCell, EmptyGraspOpensAndRetries) {
  Rig rig;
  rig.belt_item_solid = false;
  ASSERT_TRUE(rig.run_until_event("no item; retrying", 20.0)) << rig.event_log();
  EXPECT_EQ(rig.metric("empty_grasps"), 1.0);
  EXPECT_FALSE(rig.has_event("slipped"));
  rig.belt_item_solid = true;
  ASSERT_TRUE(rig.run_until([](const Rig& r) { return r.held; }, 20.0)) << rig.event_log();
  EXPECT_EQ(rig.count_events("conveyor marker: grasp at"), 2) << rig.event_log();
}

// A full box (twelve shells, 4 × 3): the cell holds instead of picking what it cannot place; space again (the
// co-worker takes shells out) → it picks again (scenario box_filling_resume).
std::vector<Vec2> full_box() {
  std::vector<Vec2> items;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 3; ++j) items.push_back(Vec2(-0.0945 + 0.063 * i, -0.0645 + 0.0645 * j));
  return items;
}

TEST(BoxFillingCell, HoldsWhileTheBoxIsFullAndPicksWhenSpaceAppears) {
  Rig rig;
  rig.box_items = full_box();
  ASSERT_TRUE(rig.run_until_event("no free subgrid", 10.0)) << rig.event_log();
  EXPECT_EQ(rig.task_state(), "holding: box full");
  rig.run_for(3.0);
  EXPECT_EQ(rig.task_state(), "holding: box full");
  EXPECT_FALSE(rig.has_event("conveyor marker: grasp at")) << rig.event_log();  // nothing picked into a full box
  EXPECT_FALSE(rig.cell->done());  // max_hold_s unset in this test: the hold lasts
  std::erase_if(rig.box_items, [](const Vec2& c) { return c.x() > 0.09; });  // a row of three taken out
  ASSERT_TRUE(rig.run_until_event("free subgrid again", 10.0)) << rig.event_log();
  ASSERT_TRUE(rig.run_until([](const Rig& r) { return r.has_event("conveyor marker: grasp at"); }, 5.0))
      << rig.event_log();
  EXPECT_NE(rig.task_state(), "holding: box full");
  EXPECT_GT(rig.metric("time_holding_box_full"), 3.0);
}

TEST(BoxFillingCell, AFullBoxHeldForMaxHoldIsDone) {
  Rig rig([](BoxFillingParams& p) { p.max_hold_s = 2.0; });
  rig.box_items = full_box();
  ASSERT_TRUE(rig.run_until_event("no free subgrid", 10.0)) << rig.event_log();
  const double full = rig.time();
  ASSERT_TRUE(rig.run_until([](const Rig& r) { return r.cell->done(); }, 5.0));
  EXPECT_NEAR(rig.time() - full, 2.0, 0.1);
  EXPECT_EQ(rig.task_state(), "done: box full");
  EXPECT_EQ(rig.metric("box_full"), 1.0);
  EXPECT_EQ(rig.cell->failure(), nullptr);
}

// NaN in the joint reading (a faulty driver): finite torques throughout (the controller's safe hold), and the cell
// carries on when the reading is good again.
TEST(BoxFillingCell, NanJointsGiveFiniteTorquesAndTheCellCarriesOn) {
  Rig rig;
  ASSERT_TRUE(rig.run_until_event("conveyor marker: grasp at", 10.0)) << rig.event_log();
  rig.run_for(0.5);
  rig.nan_joint = true;
  for (int k = 0; k < 200; ++k) {
    rig.tick();
    ASSERT_TRUE(rig.out.commands[0].tau.allFinite()) << "step " << k;
  }
  rig.nan_joint = false;
  ASSERT_TRUE(rig.run_until([](const Rig& r) { return r.held; }, 15.0)) << rig.event_log();  // it picks
  EXPECT_EQ(rig.step_allocations, 0);
}

}  // namespace
}  // namespace cellmate::cells
