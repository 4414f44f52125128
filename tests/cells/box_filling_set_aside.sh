#!/usr/bin/env bash
# box_filling_set_aside.sh — a held shell the cell cannot place is put down in a known spot, not carried for ever
# (ctest scenario.box_filling_set_aside; the fill-mode "give up" of issue 5, no item lost silently).
# scenarios/box_filling.yaml for 45 s with abort_force 5 N (every slide into the corner aborts, as in
# box_filling_overload.sh), max_retries 1 and set_aside at (0.20, 0.45, 0.75): a free spot on the bench beside
# the box, within the Panda's reach (tests/data/scenarios/box_filling_set_aside.yaml). From DIR/summary.json:
#   - "giving up this item after 1 retries", then "setting the item aside at (0.200, 0.450, 0.750)" and "item set
#     aside", metric items_set_aside >= 1;
#   - the shell lies on the bench within 3 cm of the spot; the arm goes back to the conveyor (a grasp after it);
#   - nothing lost.
#   bash box_filling_set_aside.sh <path/to/cellmate> <repo root> <workdir>
. "$(dirname "$0")/lib.sh"
lib_init box_filling_set_aside "$@"
make_scenario "$root/scenarios/box_filling.yaml" "$root/tests/data/scenarios/box_filling_set_aside.yaml" \
  "$work/set_aside.yaml"
run_scenario "$work/set_aside.yaml" "$work/run" --duration 45 --no-log
summary_check "$work/run" <<'PY'
gave = ev_t("giving up this item after 1 retries")
going = ev_t("setting the item aside at (0.200, 0.450, 0.750)")
done = ev_t("item set aside")
expect(gave and going and done and m["items_set_aside"] >= 1,
       "a set-aside (gave up {gave}, going {going}, done {done}, items_set_aside {m['items_set_aside']:.0f})")
if done:
    near = [i["id"] for i in items if i["where"] == "on:bench" and math.dist(i["position"][:2], (0.20, 0.45)) < 0.03]
    expect(near, "a shell on the bench within 3 cm of the set-aside spot: {near}")
    expect([t for t in ev_t("conveyor marker: grasp") if t > done[0]], "a pick after the set-aside at {done[0]:.2f} s")
PY
expect_nothing_lost "$work/run"
lib_finish
