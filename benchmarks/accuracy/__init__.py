"""What accuracy costs in time: error against ground truth vs render time, knob by knob.

    python -m benchmarks.accuracy [--quick] [--export DIR]

Two study scenes (`SCENES`), each with a ground truth:

  spheres   three Blinn-Phong spheres on a plane under a point light. Made of
            analytic shapes, so the truth is the ray-cast path
            (`visibility="raycast"`: exact spheres and plane, exact normals,
            float64), supersampled REF_SAMPLES x REF_SAMPLES per pixel.
  teapot    Newell's teapot alone (a mesh: there is no analytic surface to
            ray cast), so the truth is the teapot at the highest tessellation
            (REF_LEVEL), Phong-shaded, supersampled REF_SAMPLES per axis.

From one base setting (Phong shading, moderate tessellation, 1 sample,
z-buffer, Numba, the scene's Blinn-Phong material, float64) one knob at a
time is swept while the others stay fixed (`KNOBS`): shading mode,
tessellation (per shading mode), supersampling, A-buffer coverage masks,
visibility path, shading precision (float64, float32), reflection model
(each model against its own reference: the models differ in look, not in
accuracy), backend, and hard shadows: shadow map size and PCF radius,
against the ray cast with shadow rays (spheres only: the truth for shadows
is the ray cast), area-light samples (the point light as a rectangle of N
samples with soft shadows, against the ray cast with 256 samples and a
shadow ray each; spheres only), and texture filtering (nearest, bilinear,
trilinear with mipmaps) on the checker scene only, against its supersampled
reference.

Every setting is measured by `result.stats["time"]["render"]` (the sum of
the pipeline's stages, Numba compile excluded; the compile or cache load of
the first call is reported apart), the median of at least `repeats` runs
after one warm-up run (more, up to MAX_REPEATS, until MIN_TIMED_S of timed
runs), the settings of one knob interleaved (`study.measure_together`), with
the interquartile range as its noise; and by its error against the reference
(`rasterizer.image.compare.image_errors`: RMSE and max error of linear RGB,
PSNR of the 8-bit sRGB encodings).

Writes docs/accuracy.csv, docs/img/accuracy_*.png (the Pareto plot, one
plot per knob, reference and error images) and docs/accuracy.md. The
study itself (`run_study`) needs no matplotlib; only the plots import it.
`--export DIR` writes the study scenes as TOML and their references as .npy
(for `rasterizer render SCENE --reference REF.npy`) and exits.
"""

# The study is in three parts: the measurements (study), their reading (analysis) and what is
# written from them (report). Their names are reachable as benchmarks.accuracy.<name>;
# `python -m benchmarks.accuracy` runs __main__.
from benchmarks.accuracy.analysis import pareto_front, pareto_points, pick, reading, short_label
from benchmarks.accuracy.report import (
    DOCS, KNOB_TITLES, error_images, plot, table, write_csv, write_error_png, write_png, write_report,
)
from benchmarks.accuracy.study import (
    AREA_LIGHT_SIZE, AREA_REF_SAMPLES, AREA_SAMPLES, AREA_SAMPLES_QUICK, BACKENDS, COVERAGES, CSV_COLUMNS, FULL_REF_SAMPLES, FULL_REPEATS, FULL_SIZE, KNOBS, MODELS, PARETO_KNOBS,
    PRECISIONS, QUICK_REF_SAMPLES, QUICK_REPEATS, QUICK_SIZE, SAMPLES, SCENES, SHADINGS, SHADOW_BASE_MAP,
    SHADOW_BASE_MAP_QUICK, SHADOW_KNOBS, SHADOW_MAPS, SHADOW_MAPS_QUICK, SHADOW_PCF, VISIBILITIES, Config,
    Measured, Study, StudyScene, export, knob_settings, measure, run_study, spheres_scene, teapot_scene,
    thread_check, with_area_light,
)
