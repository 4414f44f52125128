#!/usr/bin/env bash
# rzeppa_jam.sh — seed 004's second experiment (L467–469) in the simulator (ctest scenario.rzeppa_jam, campaign):
# scenarios/rzeppa_jam.yaml — ball III jams the cage; tau_s (eq. (24)) stops the arm; the operator's hand at the joint
# frees it; the arm resumes only once the wrench is back and the hand has left (L375), and the assembly completes.
# Measured at seed 1: jammed at 48.6 s, stopped 50.5 s (m_x −25.0 N m), freed 66.0 s, resumed 69.5 s, 159.5 s in all.
#   bash rzeppa_jam.sh <path/to/cellmate> <repo root> <workdir>
. "$(dirname "$0")/lib.sh"
lib_init rzeppa_jam "$@"
run_scenario "$root/scenarios/rzeppa_jam.yaml" "$work/run" --seed 1 --no-log --no-report
summary_check "$work/run" <<'PY'
ev = [(e["t"], e["text"]) for e in j["events"]]
jam = [t for t, x in ev if x.startswith("rig: jammed")]
freed = [t for t, x in ev if x.startswith("rig: jam freed")]
stops = [t for t, x in ev if x.startswith("safety stop (tau_s") and jam and t > jam[0]]
resumes = [t for t, x in ev if x.startswith("resume") and freed and t > freed[0]]
note(f"jammed {jam}, first stop after it {stops[:1]}, freed {freed}, resumed {resumes[:1]}; "
     f"assembly {m['assembly_time']:.1f} s, {m['balls_inserted']:.0f} balls")
expect(jam and stops and freed and resumes, "jam -> tau_s stop -> freed -> resume")
expect(stops and freed and stops[0] < freed[0] < resumes[0], "stopped before the jam was freed, resumed after")
expect(o["completed"] and o["failure"] is None and m["balls_inserted"] == 5, "completed with five balls")
expect(m["peak_tcp_speed"] < 0.25, "TCP under 0.25 m/s: {m['peak_tcp_speed']:.3f}")
PY
lib_finish
