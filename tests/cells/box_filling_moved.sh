#!/usr/bin/env bash
# box_filling_moved.sh — seed 000 §3.1/§5: "the box pose is computed at the beginning of every iteration", so a box
# the co-worker moved is followed (ctest scenario.box_filling_moved). scenarios/box_filling.yaml for 45 s with the
# co-worker's script replaced (tests/data/scenarios/box_filling_moved.yaml): at 0.5 s they walk to the bench, push
# the box 4 cm away from them and turn it by 0.30 rad (measured: done at 22 s; the arm yields to their hand
# meanwhile), then leave; the spares on the bench are left out (box_filling_no_spares.yaml: the hand pushed through
# them). From DIR/summary.json (simulator truth):
#   - the box did move (≥ 3 cm, yaw ≥ 0.2 rad) — else the test tests nothing;
#   - the robot placed the first shell into the moved box, in Alg. 1's first place of an empty box: the corner at
#     the box's own origin (box_xy within 4 cm of (0.03, 0.03); measured (0.038, 0.047): the front finger pad keeps
#     it off the wall. The old world place would be ~12 cm off in this frame);
#   - nothing lost, no command refused.
#   bash box_filling_moved.sh <path/to/cellmate> <repo root> <workdir>
. "$(dirname "$0")/lib.sh"
lib_init box_filling_moved "$@"
d=$root/tests/data/scenarios
make_scenario "$root/scenarios/box_filling.yaml" "$d/box_filling_no_spares.yaml" "$work/no_spares.yaml"
make_scenario "$work/no_spares.yaml" "$d/box_filling_moved.yaml" "$work/moved.yaml"
run_scenario "$work/moved.yaml" "$work/run" --duration 45 --no-log
summary_check "$work/run" <<'PY'
box = [b for b in boxes if b["id"] == "box"][0]
moved = math.dist(box["position"][:2], (0.47, 0.32))  # from the scenario's box centre (bench (0.35, 0.15) + (0.12, 0.17))
expect(moved >= 0.03 and abs(box["yaw"]) >= 0.2,
       "the box moved {100 * moved:.1f} cm and turned {box['yaw']:.2f} rad (>= 3 cm, >= 0.2 rad)")
placed = [i for i in items if i["id"].startswith("shell") and i["where"] == "in_box:box"]
expect(m["items_placed_by_robot"] >= 1 and placed,
       "a shell placed in the moved box ({m['items_placed_by_robot']:.0f} placed)")
if placed:
    x, y = placed[0]["box_xy"]
    # 4 cm since session 16: with the pads across the box's diagonal (place_finger_angle) the slide into the turned
    # box's corner stopped at (0.050, 0.055); a shell placed by the box's old pose would be off by the 13.6 cm move.
    expect(math.dist((x, y), (0.03, 0.03)) <= 0.04,
           "the first shell at ({x:.3f}, {y:.3f}) in the box frame, within 4 cm of its corner (0.03, 0.03)")
PY
expect_nothing_lost "$work/run"
expect_no_refused "$work/run"
lib_finish
