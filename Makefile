# flume: the staged pipeline, one folder per case under $(RUNS)/<case>/.
#
#   make run                       the main job: case 1 end to end at the preview resolution (30 min)
#   make RES=default rao-all       the five seakeeping cases to the RAO table (RES=preview|default|fine)
#   make REFINE=2 run              the same with a fine box around the hull at dp / 2 (two resolutions)
#   make REFINE=2 TIME_STEP_RATIO=2 run   ... with the coarse level stepping at twice the fine dt
#   make dambreak                  the 2D dam break against Martin and Moyce (2 minutes)
#   make test                      the test suite (release mode)
#   make roll-decay                roll decay of the hull, two resolutions, two tanks (hours)
#   make hull-rest                 the hull settling in still water against hydrostatics (35 min)
#   make hull-rest-refine          the same, the half tank with a fine box around the hull (1.5 hours)
#   make flume2d                   the paper's 2D wave-current flume, cases 2-4 at three dp (hours)
#   make flume2d-refine            case 3's flume with a fine box over its gauges, against one dp
#   make waves2d-box               a floating box in waves with a fine box around it, against one dp
#   make waves2d-tank              the same tank's wave through the fine box without the body
#   make sponge2d                  what the roll decay's sponge layers reflect, old and new (12 min)
#   make sweep CASE=case3          a seakeeping case's RAO error against wall time over dp, coefh (hours)
#   make sweep-plan CASE=case3     what each point of that sweep will cost (sph plan), before it runs
#   make sweep-table CASE=case3    the sweep's table and plot of the points run so far
#   make sweep-flume2d             case 3's wave error against wall time over dp and coefh (hours)
#   make plan                      what rao-all will cost at RES, before it runs (sph plan)
#   make current60                 60 s of uniform current through the open 2D flume (minutes)
#   make stability                 the hard scenes of cases/stability/ with their checks (2 hours)
#   make fuzz                      every file reader fed mutated files (minutes)
#   make flume-check               the hull's near field without the hull: wave and current at the CG (hours)
#   make flume-check-2d            the same on each near field's 2D twin, a gauge every 0.1 L_WL (minutes)
#   make DP=0.01 RUNS=runs/dp0.01 runs/case2/wave.csv    another resolution, its own folder
#   make PORTABLE=1 RUN="srun -c 16" -j 5 rao-all        a cluster: a portable build, each stage through a scheduler
#   make portable-check            the portable build gives this machine's build's bits (minutes)
#
# Stages: gencase -> particles.bin; wavegen -> wave.csv, inlet.bin; sph -> run.csv, gauges.csv, body_<name>.csv;
# motion -> motion.csv; rao -> rao.csv. See README.md and docs/formats.md.
#
# A run folder (the mission's: $(RUNS)/<res>/dp<dp>/<case>/), what to open first:
#   run.csv          did it complete (status), how long, how fast; cost.png where the time went
#   motion.png       heave and pitch against time: the transient cut, the window, the fit
#   snapshots/run.pvd  the whole run in ParaView as one time series (beside gauges.vtk)
#   body_hull.csv    the hull's motion and the fluid's force on it; gauges.csv the gauges
#   motion.csv       amplitudes, phases, accelerations, resistance; rao.md the table
#   checkpoint.bin   where a stopped run goes on from (make resumes it)
#   case.key         the case but its comment lines, and the overrides, that the folder was made
#                    from: editing a comment does not make the particles again (nor drop the checkpoint)

CARGO ?= cargo
# Job launcher prefix for the heavy stages (e.g. RUN="srun -c 16" or RUN="sbatch --wait ...").
RUN ?=
# Resolution overrides of the cases/ rules; empty means the case's own default.
DP ?=
COEFH ?=
RUNS ?= runs
# Where the pattern rules find cases/<case>.toml (the near-field targets point it at the cases
# gencase near-field writes into a run folder).
CASES ?= cases
SEAKEEPING := case1 case2 case3 case4 case5

# PORTABLE=1 builds for a documented x86-64 level, PORTABLE_CPU (x86-64-v3: AVX2, FMA, BMI2;
# every x86 server since about 2013-2015), into target/portable, instead of this machine's own CPU
# (.cargo/config.toml): a binary built for -C target-cpu=native stops with SIGILL on a node older
# than the machine that built it, as on a cluster whose login node builds. Rust fuses no FMA
# unasked and the pair loop's lanes do not mix, so both builds give the same bits
# (make portable-check); x86-64-v2 for nodes older still, at about half the pair loop's speed.
PORTABLE ?=
PORTABLE_CPU ?= x86-64-v3
ifeq ($(PORTABLE),1)
export RUSTFLAGS := -C target-cpu=$(PORTABLE_CPU)
export CARGO_TARGET_DIR := target/portable
BIN := target/portable/release
else
BIN := target/release
endif
OVERRIDE := $(if $(DP),--dp $(DP)) $(if $(COEFH),--coefh $(COEFH))
# sph alone: TIME_STEP_RATIO=2 steps a two-level case's coarse level once while its fine level
# steps twice (the case's [refine] time_step_ratio; docs/solver.md, "Two resolutions").
TIME_STEP_RATIO ?=
SPH_OVERRIDE := $(if $(TIME_STEP_RATIO),--time-step-ratio $(TIME_STEP_RATIO))

.PHONY: FORCE help build run test dambreak plan sweep sweep-plan sweep-table portable-check lint bench clean distclean rao-all hull roll-decay hull-rest hull-rest-refine flume2d flume2d-refine waves2d-box waves2d-tank sponge2d sweep-flume2d current60 stability fuzz bench-gencase flume-check flume-check-2d
.SECONDARY:
.DELETE_ON_ERROR:
.SECONDEXPANSION:

help:
	@sed -n '3,/^$$/p' Makefile | sed 's/^# \{0,1\}//'

build:
	$(CARGO) build --release --workspace

# Does $(CASES)/<case>.toml have an [inlet]? Then sph needs the inlet grid.
inlet_of = $(if $(shell grep -qs '^\[inlet\]' $(CASES)/$(1).toml && echo y),$(RUNS)/$(1)/inlet.bin)

# The case as its run folder's files were made from: the case's lines but its comment lines, and
# the overrides. Rewritten only when that changes, so that a comment edited in a case does not
# make its particles again (which would also drop a stopped run's checkpoint), while any other
# change, or another --dp into the same folder, does. A folder made before this key existed gets
# one dated as its case, so that its files stand.
$(RUNS)/%/case.key: $(CASES)/%.toml FORCE
	@mkdir -p $(@D)
	@{ grep -v '^[[:space:]]*#' $<; echo "# overrides: $(OVERRIDE)"; } > $@.tmp
	@if cmp -s $@.tmp $@; then rm -f $@.tmp; \
	elif [ ! -f $@ ] && [ $(@D)/particles.bin -nt $< ]; then mv $@.tmp $@; touch -r $< $@; \
	else mv $@.tmp $@; fi
FORCE:

$(RUNS)/%/particles.bin: $(RUNS)/%/case.key | build
	$(RUN) $(BIN)/gencase $(CASES)/$*.toml -o $(@D) $(OVERRIDE)

$(RUNS)/%/wave.csv $(RUNS)/%/inlet.bin: $(RUNS)/%/case.key | build
	$(RUN) $(BIN)/wavegen $(CASES)/$*.toml -o $(@D) $(OVERRIDE)

# A run stopped part-way (make's target deleted, its checkpoint kept) goes on from its
# checkpoint, unless the particles were made again since (a changed case or resolution).
resume_of = $(if $(shell test $(1)/checkpoint.bin -nt $(1)/particles.bin && echo y),--resume)
# START_FROM: a calm-water checkpoint the run starts from (sph --start-from), unless it resumes.
start_of = $(or $(call resume_of,$(1)),$(if $(START_FROM),--start-from $(START_FROM)))
# END: stop at this simulated time instead of the case's (sph --end).
$(RUNS)/%/run.csv: $(RUNS)/%/case.key $(RUNS)/%/particles.bin $$(call inlet_of,$$*) | build
	$(RUN) $(BIN)/sph $(CASES)/$*.toml -o $(@D) $(OVERRIDE) $(SPH_OVERRIDE) $(if $(END),--end $(END)) $(call start_of,$(@D))

# MOTION_ARGS: how motion cuts the transient (by default detected, from the wave's full height).
# MOTION_POINTS: the points whose vertical acceleration motion reports beside the CG's: the
# C2s bow at 0.9 L_WL from the transom, (0.9 - 0.394) L_WL ahead of the CG. MOTION_BODY: the
# body whose series motion reads (body_<name>.csv).
MOTION_POINTS ?= --point bow:0.7286
MOTION_BODY ?= hull
$(RUNS)/%/motion.csv: $(RUNS)/%/run.csv $(RUNS)/%/wave.csv | build
	$(BIN)/motion $(@D)/body_$(MOTION_BODY).csv --case $(CASES)/$*.toml -o $@ --plot $(@D)/motion.png $(MOTION_POINTS) $(MOTION_ARGS)
	$(BIN)/rao cost $(@D)

# Dam-break surge front against Martin and Moyce (1952).
$(RUNS)/%/front.csv $(RUNS)/%/front.png: $(RUNS)/%/run.csv | build
	$(BIN)/rao front $(@D) --case $(CASES)/$*.toml

$(RUNS)/%/rao.csv: $(RUNS)/%/motion.csv | build
	$(BIN)/rao $(@D) -o $@ --cost

# The mission (docs/mission.md): the seakeeping cases of MISSION in their near field (gencase
# near-field) at the resolution RES names, the calm water run once a flume (the cases of one dp
# share it), each case's wave from its checkpoint, motion past the wave's ramp, and the RAO
# table and plot against Table 4, all in $(RUNS)/$(RES)/: dp<dp>/cases/*.toml, dp<dp>/calm/,
# dp<dp>/<case>/ and rao.csv, rao.md, rao.png. make -j runs the cases of a flume side by side.
# Per resolution: coefh; the calm water [s] (the hull settles in about 0.7 s at dp 0.04 m);
# the wave's ramp [s]; the encounter periods run after its front has passed the transom and
# those of them motion cuts (default and fine: 4 and 1, since 2026-12-25; the 8 and 3 of case 1
# and case 3's three runs, cut to 4 and 1, moved no RAO by more than 0.13 %: their hull repeats
# each period's first harmonic within 0.5 % from one period after the wave's full height,
# docs/mission.md "How long a case runs"; motion warns where a period departs by --settle-tol);
# each case's dp: H/dp about 2, 2 to 2.3 (below) and 4 (the default's 2.3 was where
# the inlet's rows, then at the lattice's heights, made the wave's height within 0.3 %; since
# they are stretched over the depth any H/dp enters right, docs/solver.md; case 1 keeps 0.04 m,
# since at coefh 1.5 its 0.045 m would put the mirror plane within two kernel supports of the
# hull; at the preview and fine cases 2 and 4 share a dp, at the default each has its flume);
# the preview's shallower water, 1/kappa of the longest wave instead of the defaults' 2 (half
# the particles; the wave at the CG comes 10-15 deg late, docs/validation.md "The near field's
# 2D twin"; case 5 needs 1.5 to keep its bottom zone clear of the keel). BELOW_<res>_<case>
# (the first case of a flume) before BELOW_<res>; empty: the case's [near_field] below.
# The preview's coefh 0.8: its case 1 at 0.8, 1.0 and 1.2 gave pitch RAO +6, +29 and +60 %
# (heave -5, -1, +5 %), the calm hull riding high by about 0.8 h (docs/validation.md, "Case 1
# at the preview resolution with a narrower kernel").
RES ?= default
MISSION ?= $(SEAKEEPING)
COEFH_preview ?= 0.8
BELOW_preview ?= 1.0
BELOW_preview_case5 ?= 1.5
CALM_preview ?= 2.0
RAMP_preview ?= 0.5
PERIODS_preview ?= 5
CUT_preview ?= 2
DP_preview_case1 ?= 0.05
DP_preview_case2 ?= 0.022
DP_preview_case3 ?= 0.037
DP_preview_case4 ?= 0.022
DP_preview_case5 ?= 0.0155
# The default's coefh 1.0: its case 1 there (h 0.069 m, the h of the preview's best row) gave
# heave +4.9 %, pitch +24.4 % (docs/validation.md, "The default's coefh"); the 2D twins of all
# five near fields at their default dp carry the wave to the CG better at 1.0 than at the paper's
# 1.5, at about 0.67 of its cost (docs/validation.md, "The near field's 2D twin").
# COEFH_<res>_<case> (the first case of a flume) before COEFH_<res>.
COEFH_default ?= 1.0
CALM_default ?= 2.0
RAMP_default ?= 1.0
PERIODS_default ?= 4
CUT_default ?= 1
# Cases 2, 4 and 5 at H/dp 2.0 since 2026-12-25 (0.0191, 0.0213 and 0.0136 m at 2.3 until
# then): their 2D twins carry the same wave to the CG at 2.0 as at 2.3, within 0.1 % of H/2 and
# 0.1 deg, for 0.57 of the particle-steps (docs/validation.md, "The near field's 2D twin").
DP_default_case1 ?= 0.04
DP_default_case2 ?= 0.022
DP_default_case3 ?= 0.0322
DP_default_case4 ?= 0.0244
DP_default_case5 ?= 0.0156
COEFH_fine ?= 1.5
CALM_fine ?= 2.0
RAMP_fine ?= 1.0
PERIODS_fine ?= 4
CUT_fine ?= 1
DP_fine_case1 ?= 0.025
DP_fine_case2 ?= 0.011
DP_fine_case3 ?= 0.0185
DP_fine_case4 ?= 0.011
DP_fine_case5 ?= 0.0078
$(if $(filter $(RES),preview default fine),,$(error RES=$(RES): give preview, default or fine))
# REFINE=<ratio>: each near field with a fine box around the hull at dp / ratio (gencase
# near-field --refine; the dp above is the coarse level's), in $(RUNS)/$(RES)_refine<ratio>/
# and $(RUNS)/sweep/<case>/dp<dp>_c<coefh>_refine<ratio>/; with TIME_STEP_RATIO=<n> (the coarse
# level stepping once every n fine steps) _refine<ratio>_tsr<n>.
REFINE ?=
REFINE_SUFFIX := $(if $(REFINE),_refine$(REFINE)$(if $(TIME_STEP_RATIO),_tsr$(TIME_STEP_RATIO)))
MDIR := $(RUNS)/$(RES)$(REFINE_SUFFIX)
dp_of = $(DP_$(RES)_$(1))
flume_of = $(MDIR)/dp$(call dp_of,$(1))
# The cases of one dp, of all five whatever MISSION holds: a flume does not change with it.
group_of = $(foreach c,$(SEAKEEPING),$(if $(filter $(1),$(call dp_of,$(c))),$(c)))
# One near-field flume in folder $(1) for cases $(2) at dp $(3), coefh $(4): calm water to $(5) s,
# the ramp $(6) s, $(7) periods after the wave's front, $(8) of them cut by motion, depth $(9).
define NEAR_RULES
$(1)/cases/calm.toml: $(2:%=cases/%.toml) | build
	$(BIN)/gencase near-field $$^ --dp $(3) --coefh $(4) --wave-start $(5) --ramp $(6) --periods $(7) $(if $(9),--below $(9)) $(if $(REFINE),--refine $(REFINE)) -o $$(@D)
$(1)/calm/run.csv: $(1)/cases/calm.toml | build
	$(MAKE) --no-print-directory CASES=$$(<D) RUNS=$(1) $$@
$(2:%=$(1)/%/motion.csv): $(1)/%/motion.csv: $(1)/calm/run.csv | build
	$(MAKE) --no-print-directory CASES=$(1)/cases RUNS=$(1) START_FROM=$(1)/calm/checkpoint.bin \
	  MOTION_ARGS="--cut-periods $(8)" $$@
endef
# A per-resolution setting $(1) for the flume of cases $(2): <setting>_<res>_<its first case>
# where set, else <setting>_<res> (COEFH, BELOW, CALM, RAMP, PERIODS, CUT: e.g.
# CALM_default_case5=1.2 shortens that flume's calm water alone).
of_flume = $(or $($(1)_$(RES)_$(firstword $(2))),$($(1)_$(RES)))
near_rules = $(eval $(call NEAR_RULES,$(1),$(2),$(3),$(4),$(call of_flume,CALM,$(2)),$(call of_flume,RAMP,$(2)),$(call of_flume,PERIODS,$(2)),$(call of_flume,CUT,$(2)),$(call of_flume,BELOW,$(2))))
$(foreach d,$(sort $(foreach c,$(SEAKEEPING),$(call dp_of,$(c)))),$(call near_rules,$(MDIR)/dp$(d),$(call group_of,$(d)),$(d),$(call of_flume,COEFH,$(call group_of,$(d)))))
MISSION_DIRS := $(foreach c,$(MISSION),$(call flume_of,$(c))/$(c))
rao-all: $(MDIR)/rao.csv
$(MDIR)/rao.csv: $(MISSION_DIRS:%=%/motion.csv) | build
	$(BIN)/rao $(MISSION_DIRS) -o $@ --md $(MDIR)/rao.md --plot $(MDIR)/rao.png --plot-loads $(MDIR)/loads.png --cost

# What accuracy costs (docs/mission.md): CASE at each dp:coefh of SWEEP_<case>, each its own
# near field and calm water (RES's ramp and periods) in $(RUNS)/sweep/<case>/dp<dp>_c<coefh>/;
# rao sweep tabulates heave and pitch RAO error against wall time. A point that is RES's own run
# of CASE (its dp and coefh, CASE alone in its flume) is that run's folder, $(MDIR)/dp<dp>/<case>/:
# the same gencase near-field command, so it is not run twice. `make sweep-plan` prints what each
# point will cost (sph plan) before any runs.
# sph plan of the case file $$f (from its calm water's checkpoint), the lines that matter.
PLAN_CASE = $(BIN)/sph plan $$f --speed $(RUNS)/machine.csv --from-calm | grep -E '^(case|particles |simulated_time_s|expected_wall_time |warning)'
CASE ?= case3
SWEEP_case1 ?= 0.05:1.0 0.04:1.0 0.04:1.5 0.03:1.5
SWEEP_case3 ?= 0.037:1.0 0.0322:1.0 0.0295:1.0 0.0322:1.5
SWEEP_POINTS = $(SWEEP_$(CASE))
SWEEP_OUT = -o $(RUNS)/sweep/$(CASE)/sweep$(REFINE_SUFFIX).csv --plot $(RUNS)/sweep/$(CASE)/sweep$(REFINE_SUFFIX).png
point_dp = $(word 1,$(subst :, ,$(1)))
point_coefh = $(word 2,$(subst :, ,$(1)))
is_res_point = $(and $(filter $(call point_dp,$(1)),$(call dp_of,$(CASE))),$(filter $(call point_coefh,$(1)),$(call of_flume,COEFH,$(CASE))),$(filter 1,$(words $(call group_of,$(call point_dp,$(1))))))
point_dir = $(if $(call is_res_point,$(1)),$(call flume_of,$(CASE)),$(RUNS)/sweep/$(CASE)/dp$(call point_dp,$(1))_c$(call point_coefh,$(1))$(REFINE_SUFFIX))
$(foreach p,$(SWEEP_POINTS),$(if $(call is_res_point,$(p)),,$(call near_rules,$(call point_dir,$(p)),$(CASE),$(call point_dp,$(p)),$(call point_coefh,$(p)))))
sweep: $(foreach p,$(SWEEP_POINTS),$(call point_dir,$(p))/$(CASE)/motion.csv) | build
	$(BIN)/rao sweep $(foreach p,$(SWEEP_POINTS),$(call point_dir,$(p))/$(CASE)) $(SWEEP_OUT)
# The table and plot of the points run so far (a sweep takes several sessions), nothing run.
sweep_done = $(patsubst %/motion.csv,%,$(wildcard $(foreach p,$(SWEEP_POINTS),$(call point_dir,$(p))/$(CASE)/motion.csv)))
sweep-table: | build
	$(if $(sweep_done),$(BIN)/rao sweep $(sweep_done) $(SWEEP_OUT),\
	  @echo "make sweep-table: no point of SWEEP_$(CASE) ($(SWEEP_POINTS)) has its motion.csv yet under $(RUNS)" >&2; exit 1)
sweep-plan: $(foreach p,$(SWEEP_POINTS),$(call point_dir,$(p))/cases/calm.toml) | build
	@for d in $(foreach p,$(SWEEP_POINTS),$(call point_dir,$(p))); do echo "== $$d"; \
	  for f in $$d/cases/calm.toml $$d/cases/$(CASE).toml; do \
	  $(PLAN_CASE); done; done

# What the mission will cost before it runs: sph plan of each flume's calm water and each case.
plan: $(sort $(foreach c,$(MISSION),$(call flume_of,$(c))/cases/calm.toml)) | build
	@for f in $(sort $(foreach c,$(MISSION),$(call flume_of,$(c))/cases/calm.toml $(call flume_of,$(c))/cases/$(c).toml)); do \
	  $(PLAN_CASE); done

# Free decay of a body's roll (or another DOF): damping ratio and period, against the experiment.
$(RUNS)/%/decay_roll.csv $(RUNS)/%/decay_roll.png: $(RUNS)/%/run.csv | build
	$(BIN)/rao decay $(@D) --dof roll

# Roll decay, paper Section 5.1 (docs/validation.md): the shipped tank at two resolutions and the
# wide tank at the coarser one, each in $(RUNS)/dp<dp>/; about 34 min, 100 min and 39 min on one
# core each beside another run (dp 0.04 m, 0.03 m, wide); dp 0.03 m 56 min on 2 cores.
ROLL_DP ?= 0.04 0.03
roll-decay: build
	for dp in $(ROLL_DP); do $(MAKE) --no-print-directory DP=$$dp RUNS=$(RUNS)/dp$$dp $(RUNS)/dp$$dp/roll_decay/decay_roll.csv || exit 1; done
	$(MAKE) --no-print-directory DP=$(firstword $(ROLL_DP)) RUNS=$(RUNS)/dp$(firstword $(ROLL_DP)) $(RUNS)/dp$(firstword $(ROLL_DP))/roll_decay_wide/decay_roll.csv
	@for f in $(ROLL_DP:%=$(RUNS)/dp%/roll_decay/decay_roll.csv) $(RUNS)/dp$(firstword $(ROLL_DP))/roll_decay_wide/decay_roll.csv; do \
	  printf '%s: zeta %s, T_d %s s (experiment 0.064)\n' $$f "$$(grep '^damping_ratio,' $$f | cut -d, -f2)" "$$(grep '^period_damped_s,' $$f | cut -d, -f2)"; done

# The default hull settling in still water (docs/validation.md): draft and trim against the
# hydrostatics of its mesh, heave and pitch natural periods; about an hour on 2 cores.
hull-rest: $(RUNS)/hull_rest/rest.csv
# The same with the hull's water at dp / 2: the y >= 0 half with the symmetry plane and a fine box
# around the hull (cases/hull_rest_refine.toml); about 1.5 hours on 2 cores.
hull-rest-refine: $(RUNS)/hull_rest_refine/rest.csv
$(RUNS)/%/rest.csv: $(RUNS)/%/run.csv | build
	$(BIN)/rao rest $(@D) --case $(CASES)/$*.toml

# The wave a flume made against the wave it was given (rao waves): per gauge, along the flume.
$(RUNS)/%/waves.csv $(RUNS)/%/waves_summary.csv: $(RUNS)/%/run.csv | build
	$(BIN)/rao waves $(@D) --case $(CASES)/$*.toml $(WAVES_ARGS)

# The same wave's first harmonic along the whole 2D flume from the run's snapshots, every 2 dp
# (rao envelope), beside the gauges of waves.csv.
$(RUNS)/%/envelope.csv: $(RUNS)/%/run.csv $(RUNS)/%/waves.csv | build
	$(BIN)/rao envelope $(@D) --case $(CASES)/$*.toml

# The paper's Section 5.2 (docs/validation.md): cases 2, 3 and 4 in the empty 2D flume, each at
# every FLUME_DP in $(RUNS)/dp<dp>/. At dp 0.02 m about half an hour a case on 2 cores; the
# paper's 0.01 and 0.0075 m, hours each.
FLUME_DP ?= 0.02 0.01 0.0075
FLUME_CASES := flume2d_case2 flume2d_case3 flume2d_case4
flume2d: build
	for dp in $(FLUME_DP); do for c in $(FLUME_CASES); do \
	  $(MAKE) --no-print-directory DP=$$dp RUNS=$(RUNS)/dp$$dp $(RUNS)/dp$$dp/$$c/envelope.csv || exit 1; done; done
	@for dp in $(FLUME_DP); do for c in $(FLUME_CASES); do f=$(RUNS)/dp$$dp/$$c/waves_summary.csv; \
	  printf '%s: amplitude error up to %s %%, period %s %%, drift %s %% of H, decay %s %% per wavelength, %s s wall\n' $$f \
	  "$$(grep '^worst_amplitude_error_pct,' $$f | cut -d, -f2)" "$$(grep '^worst_period_error_pct,' $$f | cut -d, -f2)" \
	  "$$(grep '^worst_drift_pct_of_h,' $$f | cut -d, -f2)" "$$(grep '^decay_per_wavelength_pct,' $$f | cut -d, -f2)" \
	  "$$(grep '^wall_time_s,' $$f | cut -d, -f2)"; done; done

# Two resolutions in the 2D wave-current flume (docs/validation.md, "Two resolutions"): case 3's
# flume with the fine box over the gauges (cases/flume2d_case3_refine.toml, dp REFINE_DP and
# half of it), against the same flume at one resolution, each dp, to the same end (6 s, 5
# periods past the front); rao waves on each. REFINE_LEVELS picks which: refine coarse fine.
REFINE_DP ?= 0.033
REFINE_HALF := $(shell awk 'BEGIN { print $(REFINE_DP) / 2 }')
REFINE_LEVELS ?= refine coarse fine
# REFINE_TSR=2: the two-level run with multiple time stepping (its own folder, dp<dp>_tsr2/;
# the one-level runs are the same).
REFINE_TSR ?=
refine_runs = $(RUNS)/refine/dp$(REFINE_DP)
refine_two = $(refine_runs)$(if $(REFINE_TSR),_tsr$(REFINE_TSR))
flume2d-refine: build
	$(if $(filter refine,$(REFINE_LEVELS)),$(MAKE) --no-print-directory DP=$(REFINE_DP) TIME_STEP_RATIO=$(REFINE_TSR) RUNS=$(refine_two) WAVES_ARGS="--min-periods 4" $(refine_two)/flume2d_case3_refine/waves.csv)
	$(if $(filter coarse,$(REFINE_LEVELS)),$(MAKE) --no-print-directory DP=$(REFINE_DP) END=6 TIME_STEP_RATIO= RUNS=$(refine_runs)/coarse WAVES_ARGS="--min-periods 4" $(refine_runs)/coarse/flume2d_case3/waves.csv)
	$(if $(filter fine,$(REFINE_LEVELS)),$(MAKE) --no-print-directory DP=$(REFINE_HALF) END=6 TIME_STEP_RATIO= RUNS=$(refine_runs)/fine WAVES_ARGS="--min-periods 4" $(refine_runs)/fine/flume2d_case3/waves.csv)
	@for d in $(patsubst refine,$(refine_two),$(patsubst coarse,$(refine_runs)/coarse,$(patsubst fine,$(refine_runs)/fine,$(REFINE_LEVELS)))); do f=$$(ls $$d/flume2d_case3*/waves.csv 2>/dev/null | head -1); \
	  test -n "$$f" && printf "%s: " $$f && cut -d, -f1,6,8 $$f | tr '\n' ' ' && echo; done

# The floating box in waves with two resolutions (docs/validation.md, "Two resolutions"): the
# body's heave in cases/waves2d_box_refine.toml (dp BOX_DP, its box at half of it; the coarse
# level stepping at BOX_TSR times the fine dt) against the same tank at one resolution, each
# dp; motion on each over the same window (BOX_MOTION). BOX_LEVELS picks which.
BOX_DP ?= 0.02
BOX_HALF := $(shell awk 'BEGIN { print $(BOX_DP) / 2 }')
BOX_LEVELS ?= refine coarse fine
BOX_TSR ?= 2
BOX_MOTION ?= --cut-time 4.0
box_runs = $(RUNS)/waves2d_box/dp$(BOX_DP)
box_two = $(box_runs)$(if $(BOX_TSR),_tsr$(BOX_TSR))
box_make = $(MAKE) --no-print-directory MOTION_BODY=box MOTION_POINTS= MOTION_ARGS="$(BOX_MOTION)"
waves2d-box: build
	$(if $(filter refine,$(BOX_LEVELS)),$(box_make) DP=$(BOX_DP) TIME_STEP_RATIO=$(BOX_TSR) RUNS=$(box_two) $(box_two)/waves2d_box_refine/motion.csv)
	$(if $(filter coarse,$(BOX_LEVELS)),$(box_make) DP=$(BOX_DP) TIME_STEP_RATIO= RUNS=$(box_runs)/coarse $(box_runs)/coarse/waves2d_box/motion.csv)
	$(if $(filter fine,$(BOX_LEVELS)),$(box_make) DP=$(BOX_HALF) TIME_STEP_RATIO= RUNS=$(box_runs)/fine $(box_runs)/fine/waves2d_box/motion.csv)
	@for f in $(patsubst refine,$(box_two)/waves2d_box_refine,$(patsubst coarse,$(box_runs)/coarse/waves2d_box,$(patsubst fine,$(box_runs)/fine/waves2d_box,$(BOX_LEVELS)))); do \
	  test -f $$f/motion.csv && printf '%s: heave %s m, %s s wall\n' $$f "$$(grep '^heave_amplitude_m,' $$f/motion.csv | cut -d, -f2)" \
	  "$$(cut -d, -f14 $$f/run.csv | tail -1)"; done

# The same tank without the box (cases/waves2d_tank*.toml, docs/validation.md, "The wave
# through a fine box without a body"): the wave through the fine box at BOX_DP and its half (the
# coarse level at BOX_TSR times the fine dt) against the tank at BOX_DP alone, by rao waves over
# the same window (TANK_WINDOW) at gauges across the box and beside its sides; TANK_FINE=1 runs
# the tank at the fine dp too (about 45 minutes on one core) and compares against it as well.
TANK_WINDOW ?= --from 2.4 --to 6.0 --min-periods 2
TANK_FINE ?=
tank_runs = $(RUNS)/waves2d_tank/dp$(BOX_DP)
# $(call tank_compare,REFERENCE_WAVES_CSV,LABEL,OUT): per gauge, the two-level tank's first
# harmonic against the reference's (waves.csv's sixth column, ratio_to_h2).
tank_compare = paste -d, $(1) $(tank_runs)/waves2d_tank_refine/waves.csv | \
	  awk -F, 'NR == 1 { print "gauge,x_m,$(2)_h2,two_levels_h2,difference_pct"; next } \
	    { printf "%s,%s,%.3f,%.3f,%+.1f\n", $$1, $$2, $$6, $$21, 100 * ($$21 / $$6 - 1) }' | tee $(3)
tank_make = $(MAKE) --no-print-directory DP=$(BOX_DP) WAVES_ARGS="$(TANK_WINDOW)"
waves2d-tank: build
	$(tank_make) TIME_STEP_RATIO=$(BOX_TSR) RUNS=$(tank_runs) $(tank_runs)/waves2d_tank_refine/wave.csv $(tank_runs)/waves2d_tank_refine/waves.csv
	$(tank_make) TIME_STEP_RATIO= RUNS=$(tank_runs) $(tank_runs)/waves2d_tank/wave.csv $(tank_runs)/waves2d_tank/waves.csv
	@$(call tank_compare,$(tank_runs)/waves2d_tank/waves.csv,one_level,$(tank_runs)/compare.csv)
	$(if $(TANK_FINE),$(MAKE) --no-print-directory DP=$(BOX_HALF) WAVES_ARGS="$(TANK_WINDOW)" TIME_STEP_RATIO= RUNS=$(tank_runs)/fine $(tank_runs)/fine/waves2d_tank/wave.csv $(tank_runs)/fine/waves2d_tank/waves.csv)
	@if [ -n "$(TANK_FINE)" ]; then $(call tank_compare,$(tank_runs)/fine/waves2d_tank/waves.csv,uniform_fine,$(tank_runs)/compare_fine.csv); fi

# What a sponge layer reflects (docs/validation.md, "Sponges"): the roll decay's radiated wave
# (1.25 s, 0.4 m deep) in a 2D tank into the roll decay's sponge (cases/sponge2d.toml) and the
# one it replaced (sponge2d_linear.toml); rao waves separates the incident and reflected waves
# once the reflection is back at the gauges (SPONGE_WINDOW). About 6 minutes a case on one core.
SPONGE_DP ?= 0.02
SPONGE_WINDOW ?= --from 11 --min-periods 7
SPONGE_CASES := sponge2d sponge2d_linear
sponge2d: build
	for c in $(SPONGE_CASES); do $(MAKE) --no-print-directory DP=$(SPONGE_DP) WAVES_ARGS="$(SPONGE_WINDOW)" \
	  RUNS=$(RUNS)/dp$(SPONGE_DP) $(RUNS)/dp$(SPONGE_DP)/$$c/wave.csv $(RUNS)/dp$(SPONGE_DP)/$$c/waves.csv || exit 1; done
	@for c in $(SPONGE_CASES); do f=$(RUNS)/dp$(SPONGE_DP)/$$c/waves_summary.csv; \
	  printf '%s: reflection %s, %s s wall\n' $$f "$$(grep '^reflection_coefficient,' $$f | cut -d, -f2)" \
	  "$$(grep '^wall_time_s,' $$f | cut -d, -f2)"; done

# The undisturbed near-field flume (docs/near_field.md): each seakeeping case's near field
# without its hull (gencase near-field --no-hull, each case sized alone at its CHECK_DP_<case>:
# the default's dp, H/dp 2.0 for cases 2, 4, 5 and 2.3 for case 3 (case 1 at 0.045 m, 2.3): docs/validation.md,
# "The near field's 2D twin"), the wave and current at the hull's CG against what it was given (rao
# flume-check: 3 % of H/2, 5 deg, 2 % of U0). FLUME_CHECK picks the cases.
FLUME_CHECK ?= case1 case3
CHECK_COEFH ?= 1.0
CHECK_DP_case1 ?= 0.045
CHECK_DP_case2 ?= 0.022
CHECK_DP_case3 ?= 0.0322
CHECK_DP_case4 ?= 0.0244
CHECK_DP_case5 ?= 0.0156
NEAR_CHECK := $(RUNS)/flume_check
$(NEAR_CHECK)/cases/%_nohull.toml: cases/%.toml | build
	$(BIN)/gencase near-field $< --no-hull --dp $(CHECK_DP_$*) --coefh $(CHECK_COEFH) -o $(@D)
flume-check: build
	for c in $(FLUME_CHECK); do \
	  $(MAKE) --no-print-directory $(NEAR_CHECK)/cases/$${c}_nohull.toml && \
	  $(MAKE) --no-print-directory CASES=$(NEAR_CHECK)/cases RUNS=$(NEAR_CHECK) WAVES_ARGS="--min-periods 6" \
	    $(NEAR_CHECK)/$${c}_nohull/waves.csv || exit 1; done
	$(BIN)/rao flume-check $(FLUME_CHECK:%=$(NEAR_CHECK)/%_nohull) -o $(NEAR_CHECK)/flume_check.csv --md $(NEAR_CHECK)/flume_check.md

# The same check on each near field's 2D twin (gencase near-field --twin-2d: the x-z section at
# the 3D kernel's width, a gauge every 0.1 L_WL): minutes where the 3D check takes hours, and
# within 1.5 % of H/2 of it for case 1 (docs/validation.md "The near field's 2D twin"): screen a
# layout or a resolution with it first. FLUME_CHECK_2D picks the cases.
FLUME_CHECK_2D ?= case1 case2 case3 case4 case5
$(NEAR_CHECK)/cases/%_twin2d.toml: cases/%.toml | build
	$(BIN)/gencase near-field $< --twin-2d --dp $(CHECK_DP_$*) --coefh $(CHECK_COEFH) -o $(@D)
flume-check-2d: build
	for c in $(FLUME_CHECK_2D); do \
	  $(MAKE) --no-print-directory $(NEAR_CHECK)/cases/$${c}_twin2d.toml && \
	  $(MAKE) --no-print-directory CASES=$(NEAR_CHECK)/cases RUNS=$(NEAR_CHECK) WAVES_ARGS="--min-periods 6" \
	    $(NEAR_CHECK)/$${c}_twin2d/waves.csv || exit 1; done
	$(BIN)/rao flume-check $(FLUME_CHECK_2D:%=$(NEAR_CHECK)/%_twin2d) -o $(NEAR_CHECK)/flume_check_2d.csv --md $(NEAR_CHECK)/flume_check_2d.md

# Case 3 over dp and coefh: the wave's error against wall time, so the cost of accuracy shows
# (each point in $(RUNS)/sweep/dp<dp>_c<coefh>/).
SWEEP_DP ?= 0.025 0.02 0.015
SWEEP_COEFH ?= 1.0 1.5
sweep-flume2d: build
	for dp in $(SWEEP_DP); do for ch in $(SWEEP_COEFH); do \
	  $(MAKE) --no-print-directory DP=$$dp COEFH=$$ch RUNS=$(RUNS)/sweep/dp$${dp}_c$$ch $(RUNS)/sweep/dp$${dp}_c$$ch/flume2d_case3/waves.csv || exit 1; done; done
	$(BIN)/rao sweep $(foreach dp,$(SWEEP_DP),$(foreach ch,$(SWEEP_COEFH),$(RUNS)/sweep/dp$(dp)_c$(ch)/flume2d_case3)) \
	  -o $(RUNS)/sweep/flume2d_case3.csv --plot $(RUNS)/sweep/flume2d_case3.png

# The stability suite (docs/validation.md): each scene of cases/stability/ runs with its [checks]
# (a failed check stops its run and make), the slamming drop again at half the time step, the
# steep wave through rao waves; rao stability tabulates them. make test runs each coarser and
# shorter (tools/sph/tests/stability.rs). The 3D current's 60 s take most of the time.
STABILITY := dambreak_wall dambreak_wall_laminar drop hull_drop body_wall two_bodies steep_wave current3d hull5
stability: build
	for s in $(STABILITY); do $(MAKE) --no-print-directory $(RUNS)/stability/$$s/run.csv || exit 1; done
	$(MAKE) --no-print-directory $(RUNS)/stability/drop_half_dt/run.csv $(RUNS)/stability/hull_drop_half_dt/run.csv
	$(BIN)/rao waves $(RUNS)/stability/steep_wave --case cases/stability/steep_wave.toml --min-periods 8
	$(BIN)/rao mass $(RUNS)/stability/current3d
	$(BIN)/rao stability $(STABILITY:%=$(RUNS)/stability/%) $(RUNS)/stability/drop_half_dt $(RUNS)/stability/hull_drop_half_dt \
	  -o $(RUNS)/stability/stability.csv --md $(RUNS)/stability/stability.md

# A drop with dt halved (sph --cfl): its peak force against the drop's.
$(RUNS)/stability/%_half_dt/run.csv: cases/stability/%.toml $(RUNS)/stability/%/particles.bin | build
	@mkdir -p $(@D)
	cp $(RUNS)/stability/$*/particles.bin $(@D)/
	$(RUN) $(BIN)/sph $< -o $(@D) --cfl 0.1 $(OVERRIDE)

# 60 s of a uniform 1 m/s current through the open 2D flume (no wave): count, blow-up, balance.
current60: $(RUNS)/current60/mass_check.csv
$(RUNS)/current60/mass_check.csv: $(RUNS)/current60/run.csv | build
	$(BIN)/rao mass $(@D) -o $@

# The main job: one seakeeping case end to end at the preview resolution.
RUN_CASE ?= case1
run: build
	$(MAKE) --no-print-directory RES=preview MISSION=$(RUN_CASE) rao-all

# The solver's first validation: the 2D dam break's surge front.
dambreak: $(RUNS)/dambreak2d/front.png

# The portable build against this machine's: the 2D dam break's first 400 steps by each, a
# snapshot every 0.001 s and the gauges compared byte for byte.
portable-check: build
	$(MAKE) --no-print-directory PORTABLE=1 build
	@d=$(RUNS)/portable_check; rm -rf $$d; mkdir -p $$d/native $$d/portable && \
	  sed 's/^snapshot_interval *=.*/snapshot_interval = 0.001/' cases/dambreak2d.toml > $$d/case.toml && \
	  target/release/gencase $$d/case.toml -o $$d/native --no-vtk >/dev/null 2>&1 && \
	  cp $$d/native/particles.bin $$d/portable/ && \
	  target/release/sph $$d/case.toml -o $$d/native --max-steps 400 --quiet && \
	  target/portable/release/sph $$d/case.toml -o $$d/portable --max-steps 400 --quiet && \
	  for f in gauges.csv $$(cd $$d/native && ls snapshots/*.bin); do \
	    cmp $$d/native/$$f $$d/portable/$$f || { echo "portable-check: $$f differs"; exit 1; }; done && \
	  echo "portable-check: $(PORTABLE_CPU) and native give the same bits ($$(ls $$d/native/snapshots/*.bin | wc -l) snapshots, gauges.csv)"

# Regenerate the default hull (a test checks the shipped STL is what the code makes).
hull: build
	$(BIN)/gencase hull -o cases/hull/c2s_parametric.stl

test:
	$(CARGO) test --release --workspace

# Every file a stage reads, mutated FUZZ_CASES times per reader (tools/sph/tests/fuzz.rs; make
# test runs 64): no panic, no hang, a one-line refusal naming the file. A failure's seed goes to
# tools/sph/tests/fuzz.proptest-regressions (commit it) and is replayed first on every run.
FUZZ_CASES ?= 20000
fuzz:
	FUZZ_CASES=$(FUZZ_CASES) $(CARGO) test --release -p sph --test fuzz

lint:
	$(CARGO) fmt --all --check
	$(CARGO) clippy --workspace --all-targets --release -- -D warnings

# Run alone on the machine: other work on the cores measures nothing.
# The solver's speed, DBC and mDBC walls at coefh 0.8, 1.0, 1.2 and 1.5 in 3D and mDBC in 2D (the
# 2D flumes' walls); all kept in $(RUNS)/machine.csv for sph plan (docs/performance.md). Run alone.
bench: build
	$(BIN)/sph bench --save $(RUNS)/machine.csv
	$(BIN)/sph bench --walls mdbc --save $(RUNS)/machine.csv
	$(BIN)/sph bench --dimension 2 --walls mdbc --steps 100 --save $(RUNS)/machine.csv

# gencase's inside test (docs/performance.md): the default hull as made (906 triangles) and split
# 5 x 5 and 13 x 13 (22 650 and 153 114, a CAD export's size), at BENCH_DP, by the rows' test and
# by the winding number at every point; gencase's summary line gives each wall time, and each
# pair's particles are compared byte for byte. Run alone.
BENCH_DP ?= 0.02
bench-gencase: build
	@mkdir -p $(RUNS)/bench_gencase
	@for n in 1 5 13; do d=$(RUNS)/bench_gencase; \
	  $(BIN)/gencase hull --subdivide $$n -o $$d/hull$$n.stl 2>&1 | head -1; \
	  sed "s|hull/c2s_parametric.stl|hull$$n.stl|" cases/hull_rest.toml > $$d/hull$$n.toml; \
	  for m in rows winding; do printf 'subdivide %s, %s: ' $$n $$m; \
	    $(BIN)/gencase $$d/hull$$n.toml -o $$d/$$n-$$m --dp $(BENCH_DP) --inside $$m --no-vtk 2>&1 | grep -o '[0-9.]* s ->' ; done; \
	  cmp -s $$d/$$n-rows/particles.bin $$d/$$n-winding/particles.bin && echo "  the same particles" || echo "  PARTICLES DIFFER"; done

clean:
	rm -rf $(RUNS)

distclean: clean
	$(CARGO) clean
