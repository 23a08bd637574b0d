// The workgroup kernel of a flight batch: one candidate per workgroup of LANES invocations (lanes),
// for hardware adapters, whose threads the one-candidate-per-invocation kernel (step_batch) leaves
// idle at the optimizer's populations. Every lane runs the whole step on its own private copy of
// the candidate's state (kinematics, articulated-body passes, integration: the same instructions
// on the same values, so the copies stay bit-identical); the vane segments' aerodynamics, the
// step's dominant cost, is split: lane l evaluates the feathers j with j mod LANES = l
// (`feather_aero_group_<n>` of the generated schedule) and publishes their forces, torques and
// equilibria here; after a barrier every lane gathers all of them in feather order (the generated
// `feather_aero_gather`), so that the sums are the same in every lane and in every run.
//
// Control flow is uniform across a workgroup: every branch and loop bound depends only on the
// candidate (its state, which all lanes share, or its wingbeat), never on the lane, except the
// split loops, which contain no barrier. Only lane 0 stores results.

var<private> lane: u32;

// Per feather j: its vane segments' summed force and torque (about the body's centre of mass,
// world frame) and opening-twist equilibrium; per vane segment k: its bend equilibrium.
var<workgroup> lane_force: array<vec3<f32>, N_FEATHERS>;
var<workgroup> lane_torque: array<vec3<f32>, N_FEATHERS>;
var<workgroup> lane_twist_eq: array<f32, N_FEATHERS>;
var<workgroup> lane_bend_eq: array<f32, N_SEGMENTS>;

// The first feather of [first, ...) that this lane evaluates: the next j >= first with
// j mod LANES = lane.
fn lane_first(first: u32) -> u32 {
    return first + (lane + LANES - first % LANES) % LANES;
}

// A lane's place: candidate c of a dispatch of (x, y) workgroups is workgroup x + y * nx (a
// dimension holds at most 65 535 workgroups); the lane is the invocation's index in it.
struct LaneIds {
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) li: u32,
}

fn lanes_candidate(ids: LaneIds) {
    cand = ids.wid.x + ids.wid.y * ids.nwg.x;
    lane = ids.li;
}

@compute @workgroup_size(LANES)
fn step_batch_lanes(ids: LaneIds) {
    lanes_candidate(ids);
    if (cand >= params.n_candidates) { return; }
    if (status[cand] != STATUS_OK) { return; }
    load_candidate();
    let r = run_steps();
    // Every lane has read the candidate's buffers before lane 0 overwrites them.
    storageBarrier();
    if (lane == 0u) { store_candidate(r); }
    // A lane whose loops were cut (its published forces may be wrong) marks the candidate, after
    // lane 0's store of its status.
    storageBarrier();
    if (loop_budget_spent()) { status[cand] = STATUS_LOOP_BUDGET; }
}

@compute @workgroup_size(LANES)
fn probe_dynamics_lanes(ids: LaneIds) {
    lanes_candidate(ids);
    if (cand >= params.n_candidates) { return; }
    probe_candidate(lane == 0u);
}
