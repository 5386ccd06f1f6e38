import fcntl
import os
import shutil

import numpy as np
import pytest

from aircdpr.kernels.cable import cable_env
from aircdpr.ground.params import load_params


# Slow end-to-end tests (tens of seconds each, minutes on a loaded machine): marked here by node id so
# their files stay untouched, deselected by default to keep `python -m pytest` under 90 s, and run
# when CI=true (`.ci/run`), with --run-slow, or when asked for with -m. New slow tests may also carry
# @pytest.mark.slow themselves.
SLOW = {
    # issue 22 item 3: two MoorDyn ring-downs (10 and 40 segments, ~50 s)
    "tests/test_damping.py::test_ring_down_damping_does_not_depend_on_the_mesh_and_is_the_linear_models",
    "tests/test_damping.py::test_linear_model_of_the_old_damping_is_the_reviews_ring_down",  # an exact statics, ~2 s
    # issue 22 item 1: the towed rigid UAV, 10-30 s of the actor's Python loop each (and one MoorDyn catch)
    "tests/test_catch_uav.py::test_the_towed_swing_decays_at_the_linear_rate_whatever_the_step",
    "tests/test_catch_uav.py::test_a_towed_uav_settles_to_the_trim_of_an_independent_static_balance",
    "tests/test_catch_uav.py::test_the_preset_rigid_catch_stops_when_the_uav_stalls",
    "tests/test_catch_uav.py::test_the_unstable_towed_uav_stops_the_run_beyond_its_linear_aerodynamics",
    # 2-7 s each (write_maps' figures, a mission's files, a figure per map field; issue 21 item 3)
    "tests/test_names.py::test_map_and_reference_files_use_the_table",
    "tests/test_names.py::test_mission_runs_csv_uses_the_table",
    "tests/test_names.py::test_figure_map_takes_the_datasets_names",
    # 1.4-2.9 s each at load ~2 (new figure and optimiser checks; CI runs them)
    "tests/test_figures.py::test_stiffness_vs_ctll_legend_covers_no_curve_and_says_the_mass_does_not_enter",
    "tests/test_optimize_constraints.py::test_ga_that_misses_the_exhaustive_optimum_says_so",
    "tests/test_figures.py::test_map_figures_drawn_over_one_picture_keep_the_marks",
    "tests/test_docs.py::test_readme_python_examples_run",  # runs every README example, incl. a sweep
    "tests/test_mission.py::test_same_seed_same_output_and_batching_does_not_matter",
    "tests/test_sweep.py::test_killed_worker_still_gives_every_case",
    "tests/test_design.py::test_sensitivity_reports_how_the_optimum_moves",  # 9 databases
    # the whole main job (`aircdpr report`, ~11 s) and the checks of its page and files
    "tests/test_report.py::test_report_html_parses_and_numbers_come_from_files",
    "tests/test_report.py::test_report_images_exist_and_are_embedded",
    "tests/test_report.py::test_report_writes_every_step_file",
    "tests/test_report.py::test_report_page_is_readable",
    "tests/test_report.py::test_report_says_whether_the_optimum_is_firm",
    "tests/test_report.py::test_table4_errors_are_flagged_as_a_fit",
    "tests/test_report.py::test_report_text_follows_the_parameters",
    "tests/test_report.py::test_report_catch_section_reads_capture_json",
    "tests/test_report.py::test_report_writes_the_readmes_list_of_files_each_json_strict",
    "tests/test_report.py::test_report_tables_print_ranges_and_nulls_plainly",
    # whole-command runs (3-4 s each idle) whose parts the default suite tests directly
    "tests/test_workspace.py::test_map_files_say_how_they_were_computed_and_figure13_follows",
    "tests/test_design.py::test_optimize_cli_outputs",
    "tests/test_mission.py::test_mission_cli_gust_study_shows_the_flown_design",
    "tests/test_statics_exact.py::test_exact_map_every_point_converges_and_is_mirror_symmetric",  # 16 exact maps, ~9 s
    "tests/test_approximation.py::test_without_airflow_the_approximation_costs_nothing",  # 4 levels x 2 models, ~5 s
    "tests/test_approximation.py::test_the_cost_in_airflow_is_symmetric_and_as_measured",  # ~8 s
    "tests/test_statics_exact.py::test_optimize_on_the_exact_model_says_so",  # two optimize runs, ~3 s
    "tests/test_statics_exact.py::test_map_on_the_exact_model_writes_the_same_files",  # two map runs, ~4 s
    "tests/test_holding.py::test_sensitivity_keeps_the_capacity_constraint",  # three databases, ~5 s
    "tests/test_optimize_constraints.py::test_nsga2_command_of_the_issue_holds_the_uav",  # NSGA-II 20 x 250, ~3 s
    # 1.7-2.8 s each: the default suite stays well under 90 s (CI runs them)
    "tests/test_design.py::test_exact_power_kinematics_keep_the_optimum",
    "tests/test_sensitivity.py::test_sensitivity_builds_only_the_pb_databases",
    "tests/test_report.py::test_readme_optimisation_table_is_what_the_code_computes",
    "tests/test_mission.py::test_small_hook_window_lowers_success",
    "tests/test_fuzz.py::test_bad_paths_are_refused",
    # MoorDyn runs: 20/40/80 segments (~25 s) and a 2.5 s impulse ring-down (~4 s)
    "tests/test_dynamics.py::test_segment_study_shows_the_hold_error_is_moordyns_discretisation",
    "tests/test_dynamics.py::test_impulse_ring_down_matches_the_natural_frequencies_of_the_stiffness_analysis",
    "tests/test_dynamics.py::test_reeling_moves_the_rod_to_the_exact_pose_of_the_new_lengths",
    "tests/test_dynamics.py::test_capture_command_writes_capture_nc_and_capture_json",  # ~1.5 s idle, 2.3 loaded
    # the capture's files: a catch, four figures and the animation page written (~2.5 s), a hold (~1.5 s)
    "tests/test_capture_output.py::test_capture_figures_are_pngs_of_their_size_and_listed_in_capture_json",
    "tests/test_capture_output.py::test_animation_page_embeds_the_decimated_run",
    "tests/test_capture_output.py::test_hold_writes_no_rope_figure",
    "tests/test_dynamics.py::test_slow_move_ends_at_the_exact_pose_of_the_final_commands",  # ~1.7 s idle
    "tests/test_dynamics.py::test_telescopic_extension_settles_at_the_exact_pose_of_the_new_length",  # ~1.2 s idle
    "tests/test_dynamics.py::test_a_sweep_with_a_capture_table_runs_a_catch_per_case_on_dask",  # ~3.3 s idle
    "tests/test_dynamics.py::test_track_command_is_deterministic_in_its_seed",  # two tracks written, ~4 s idle
    # issue 19: the report's sentences from its files (the report above); a recorded mission run drawn twice
    "tests/test_report.py::test_report_sentences_state_the_runs_numbers",
    "tests/test_figures.py::test_mission_run_figure_tells_every_line_apart_and_shows_the_command",
    # issue 21: the API reference built as CI builds it (~30 s at load ~3) and a build a warning fails (~2 s)
    "tests/test_api_reference.py::test_the_reference_builds_without_a_warning_and_has_a_page_per_module",
    "tests/test_api_reference.py::test_a_warning_fails_the_build_and_is_named",
    # issue 21: every module imported in a fresh interpreter (~3 s idle); the in-process walk of
    # test_every_result_class_is_listed_once stays in the default suite
    "tests/test_results.py::test_walking_the_package_imports_every_module_and_never_exits",
    # issue 21: the tutorial run as a script (its five tasks, a 0.5 s catch on MoorDyn; ~25 s idle)
    "tests/test_tutorial.py::test_tutorial_runs_as_documented",
    # issue 22 item 2 (the carrier): MoorDyn holds and catches (~3-10 s each), a 1e6-sample Dryden series (~5 s)
    "tests/test_carrier.py::test_steady_load_factor_holds_at_the_forward_statics_of_n_g",
    "tests/test_carrier.py::test_a_gust_of_zero_amplitude_changes_nothing",
    "tests/test_carrier.py::test_moordyns_dynamic_current_starts_the_gust_at_its_time",
    "tests/test_carrier.py::test_the_carrier_settings_are_recorded",
    "tests/test_carrier.py::test_dryden_series_has_the_variance_and_the_spectrum_of_mil_f_8785c",
    "tests/test_carrier.py::test_the_rod_and_the_uav_feel_the_gust_at_the_steps_time",
    # issue 23 item 1: the quasi-static engine's hold, expansion, impulse (~3-10 s each at load ~3) and a
    # 3 s catch on it and on MoorDyn (~1 min)
    "tests/test_cable_engine_quasi_static.py::test_a_hold_is_the_exact_forward_statics",
    "tests/test_cable_engine_quasi_static.py::test_the_expansion_between_anchors_is_the_exact_cable_to_its_tolerance",
    "tests/test_cable_engine_quasi_static.py::test_impulse_ring_down_matches_the_natural_frequencies_of_the_stiffness_analysis",
    "tests/test_cable_engine_quasi_static.py::test_a_default_catch_follows_moordyn",
    # issue 23 item 2: three 1.5 s catches batched and each alone (~10-20 s each at load ~3)
    "tests/test_batch.py::test_a_batch_is_each_run_alone",
    "tests/test_batch.py::test_a_failing_run_is_flagged_and_the_others_go_on",
    # issue 23 items 1 and 3: three 4 s catches on MoorDyn and the quasi-static engine (~1 min each at load ~3),
    # an exact forward statics with its compliance (~2-5 s)
    "tests/test_cable_engine_agreement.py::test_a_catch_on_the_quasi_static_engine_agrees_with_moordyn",
    "tests/test_cable_engine_fidelity.py::test_the_rod_frequency_is_the_stiffness_analysis_at_the_release_pose",
    "tests/test_cable_engine_fidelity.py::test_a_quasi_static_hold_where_moordyn_rings_differently_is_flagged",  # ~3-9 s
    # the default suite's slowest (2.5-14 s each, measured 2026-12-18 with --durations): kept under its 90 s by
    # running them with the slow ones (CI runs all)
    "tests/test_docs.py::test_readme_numbers_are_what_the_examples_compute",
    "tests/test_dynamics.py::test_capture_command_catch_writes_the_rope_and_the_uav",
    "tests/test_dynamics.py::test_catch_without_air_and_damping_conserves_energy",
    "tests/test_mission.py::test_mission_cli_outputs",
    "tests/test_design.py::test_ga_reaches_the_exhaustive_optimum",
    "tests/test_mission.py::test_outcomes_sum_to_runs",
    "tests/test_workspace.py::test_infeasible_points_are_flagged_through_the_map_files",
    "tests/test_cable_engine_choice.py::test_capture_command_takes_the_engine_and_records_it",
    "tests/test_design.py::test_nsga2_front_is_non_dominated_over_every_candidate",
    "tests/test_design.py::test_every_parameter_that_changes_e_and_p_reaches_the_cache_key",
    "tests/test_dynamics.py::test_feedback_divides_the_static_error_by_one_plus_the_gain",
    "tests/test_dynamics.py::test_track_winches_feed_forward_the_inverse_statics_of_the_missions_command",
    "tests/test_statics.py::test_retry_recovers_from_a_bad_start",
    "tests/test_workspace.py::test_forward_failures_are_flagged_through_the_map_files",
    "tests/test_cache.py::test_optimize_cli_recovers_from_an_empty_cache_file",
    "tests/test_dynamics.py::test_capture_command_move_writes_the_tracking_figures",
    "tests/test_holding.py::test_holding_study_of_a_weightless_uav_is_the_free_robot",
    "tests/test_capacity.py::test_margin_is_zero_where_the_min_norm_tensions_stop_being_feasible",
    "tests/test_cli.py::test_reproduce_cable_writes_tables_and_figures",
    "tests/test_design.py::test_cache_reuses_and_invalidates",
    "tests/test_layers.py::test_importing_a_non_output_module_leaves_matplotlib_out",
    "tests/test_lazy_imports.py::test_closed_form_map_needs_no_integrator_and_exact_loads_it",
    "tests/test_params.py::test_any_value_for_any_key_is_accepted_or_refused_naming_it",
    "tests/test_holding.py::test_database_holding_columns_are_the_interception_spaces",
    "tests/test_holding.py::test_require_capacity_moves_the_optimum_when_the_uav_is_heavy",
    "tests/test_cable_engine_choice.py::test_the_engine_is_chosen_by_name_by_the_parameters_or_by_a_factory",
}


def pytest_addoption(parser):
    parser.addoption("--run-slow", action="store_true", help="also run the tests marked slow")


def _run_slow(config) -> bool:
    return (os.environ.get("CI", "").strip().lower() in ("true", "1") or config.getoption("--run-slow")
            or "slow" in (config.getoption("markexpr") or ""))


def pytest_collection_modifyitems(config, items):
    for item in items:
        if item.nodeid.split("[")[0] in SLOW:
            item.add_marker(pytest.mark.slow)
    if _run_slow(config):
        return
    named = {a.split("[")[0] for a in config.args if "::" in a}  # a test asked for by name runs
    slow = [it for it in items if it.get_closest_marker("slow") and not any(
        it.nodeid.split("[")[0].endswith(n.split("tests/", 1)[-1]) for n in named)]
    if slow:
        config.hook.pytest_deselected(items=slow)
        items[:] = [it for it in items if it not in slow]


def pytest_report_header(config):
    return ("slow tests: run (CI=true, --run-slow or -m)" if _run_slow(config)
            else "slow tests: deselected (set CI=true or pass --run-slow to run them)")


@pytest.fixture(scope="session", autouse=True)
def _private_cache(tmp_path_factory):
    """Tests never write the user's cache (~/.cache/aircdpr)."""
    mp = pytest.MonkeyPatch()
    mp.setenv("AIRCDPR_CACHE_DIR", str(tmp_path_factory.mktemp("aircdpr-cache")))
    yield
    mp.undo()


@pytest.fixture(scope="session")
def paper():
    return load_params("paper")


@pytest.fixture(scope="session")
def cable_test():
    return load_params("paper-cable-test")


@pytest.fixture(scope="session")
def env(paper):
    return cable_env(paper)


@pytest.fixture
def rng():
    return np.random.default_rng(20261213)


def pytest_configure(config):
    config.addinivalue_line("markers", "slow: end-to-end tests of more than a few seconds")


@pytest.fixture(scope="session")
def report_dir(tmp_path_factory, worker_id):
    """One whole `aircdpr report` run (on `aircdpr init`'s file, CTLL step 500 N, an empty cache) that
    the report's and the browser's tests read: run once per session, however many modules and test workers
    (pytest-xdist) use it. The workers share the session's base folder: the first to take the lock runs it,
    the others wait for it and read its files (pytest-xdist's documented way; tests only read them)."""
    from aircdpr.app.cli import main
    root = tmp_path_factory.getbasetemp() if worker_id == "master" else tmp_path_factory.getbasetemp().parent
    base, done = root / "report-shared", root / "report-shared.done"
    with open(root / "report-shared.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # released when the file closes
        if not done.exists():
            shutil.rmtree(base, ignore_errors=True)
            base.mkdir()
            cfg = base / "design.toml"
            assert main(["init", str(cfg)]) == 0
            code = main(["report", "--config", str(cfg), "--ctll-step", "500", "--cache-dir", str(base / "cache"),
                         "--out", str(base / "results")])
            assert code == 0
            done.write_text("ok")
    return base / "results"


def user_sigint() -> None:
    """preexec_fn of a child a test interrupts with SIGINT: Ctrl-C's default disposition, as in a user's
    terminal. A test run started in the background (nohup ... &) inherits SIGINT ignored, and a Python
    child that starts with SIGINT ignored never raises KeyboardInterrupt: the test would not test Ctrl-C."""
    import signal
    signal.signal(signal.SIGINT, signal.SIG_DFL)
