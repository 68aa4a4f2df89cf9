// Every field of SceneParams and RunParams, each once, with its key ("scene.<field>",
// "run.<field>"), in one fixed order: the job records (sweep/io/job_record.cpp) write and
// read them from these lists, and a job's canonical text (sweep/plan/grid.cpp) is made from
// them, so a new parameter added here reaches both.
#pragma once

namespace vibroshear {

// f(key, field) for each field of a SceneParams (const or not).
template <class Scene, class F>
void visit_scene(Scene& s, F&& f) {
    f("scene.particles", s.particles);
    f("scene.restitution", s.restitution);
    f("scene.friction", s.friction);
    f("scene.stiffness", s.stiffness);
    f("scene.dt_fraction", s.dt_fraction);
    f("scene.gravity", s.gravity);
    f("scene.wall_nx", s.wall_nx);
    f("scene.wall_ny", s.wall_ny);
    f("scene.initial_packing", s.initial_packing);
    f("scene.skin", s.skin);
    f("scene.shear_speed", s.shear_speed);
    f("scene.pressure", s.pressure);
    f("scene.frequency", s.frequency);
    f("scene.amplitude", s.amplitude);
    f("scene.seed", s.seed);
    // Auto stiffness: in a job's canonical text only when on (grid.cpp), so that the
    // identity of a job without it does not depend on these fields.
    f("scene.auto_stiffness", s.auto_stiffness);
    f("scene.max_overlap", s.max_overlap);
    // The overlap model and its margin: in a job's canonical text only with auto stiffness
    // and a calibrated model (grid.cpp).
    f("scene.overlap_model", s.overlap_model);
    f("scene.overlap_margin", s.overlap_margin);
    // Tangential stiffness: in a job's canonical text only with friction (grid.cpp).
    f("scene.tangential_stiffness", s.tangential_stiffness);
    // The normal law: in a job's canonical text only when not linear (grid.cpp), and in
    // a record's checksum likewise (job_record.cpp).
    f("scene.contact_law", s.contact_law);
    // Size dispersity: likewise only when on (> 0).
    f("scene.dispersity", s.dispersity);
}

// f(key, field) for each field of a RunParams (const or not).
template <class Run, class F>
void visit_run(Run& r, F&& f) {
    f("run.transient", r.transient);
    f("run.production", r.production);
    f("run.sample_interval", r.sample_interval);
    f("run.checkpoint_interval", r.checkpoint_interval);
    f("run.histogram_bins", r.histogram_bins);
    // Adaptive production: in a job's canonical text only when target_error > 0 (grid.cpp),
    // so that the identity of a job without it does not depend on these fields.
    f("run.target_error", r.target_error);
    f("run.max_production", r.max_production);
    // The start: in a job's canonical text only when not dense (grid.cpp).
    f("run.start", r.start);
}

}  // namespace vibroshear
