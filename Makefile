# RAMP stack: the README's commands. Everything runs from the .venv that `make setup` builds.
PYTHON ?= python3
VENV := $(CURDIR)/.venv
PIP := $(VENV)/bin/python -m pip
PACKAGES := ramp_msgs_py ramp_planner ramp_sim_bridge ramp_bringup_scripts
PACKAGE_FILES := $(shell find $(PACKAGES) -type f -not -path '*/__pycache__/*' -not -path '*.egg-info*' -not -path '*/build/*')

# ament_index (and so `ros2 run`) finds our packages and the ROS wheels under the venv prefix.
export AMENT_PREFIX_PATH := $(VENV)$(if $(AMENT_PREFIX_PATH),:$(AMENT_PREFIX_PATH))
export PATH := $(VENV)/bin:$(PATH)
export RMW_IMPLEMENTATION ?= rmw_fastrtps_cpp
export ROS_AUTOMATIC_DISCOVERY_RANGE ?= LOCALHOST
# LRST's compiled CasADi functions are cached inside the venv, not in $HOME.
export RAMP_CACHE_DIR ?= $(VENV)/cache/ramp_planner

.PHONY: setup demo test bench paper sweep-demo docker-check clean

setup: $(VENV)/.packages-installed

$(VENV)/bin/python:
	$(PYTHON) -m venv $(VENV)

$(VENV)/.requirements-installed: requirements.txt | $(VENV)/bin/python
	$(PIP) install --quiet --disable-pip-version-check -r requirements.txt
	touch $@

# A regular (not editable) install, so that data_files land in the prefix: the ament index
# markers, package.xml, URDFs, and the executables under lib/<package>/ for `ros2 run`.
$(VENV)/.packages-installed: $(VENV)/.requirements-installed $(PACKAGE_FILES)
	$(PIP) install --quiet --disable-pip-version-check --no-deps --no-build-isolation \
		--force-reinstall $(addprefix ./,$(PACKAGES))
	rm -rf $(addsuffix /build,$(PACKAGES)) $(addsuffix /*.egg-info,$(PACKAGES))
	touch $@

# The models, then one of the paper's cases end to end: sim_bridge, planner and record over
# DDS, the run folder (bag, summary.json, report/) in runs/demo/, and its summary. On a free
# ROS domain: the default one may carry the user's own nodes.
demo: setup
	$(VENV)/lib/ramp_planner/describe --robot all
	rm -rf runs/demo/dual_arm_pmd
	$(VENV)/lib/ramp_bringup_scripts/run_scenario --scenario dual_arm_pmd --out runs/demo/dual_arm_pmd \
		--domain auto

test: setup
	$(VENV)/bin/python -m pytest -n auto --dist loadfile -m "not alone" test
	$(VENV)/bin/python -m pytest -m alone test

bench: setup
	$(VENV)/bin/python -m ramp_bringup_scripts.bench

# Every scenario of DESIGN.md through run_scenario (two at a time, each on its own DDS
# domain), then the comparison report: runs/paper/report/report.md and its figures.
paper: setup
	rm -rf runs/paper
	$(VENV)/lib/ramp_bringup_scripts/paper --out runs/paper

# The alpha x swing-period map of HubRobo on the rough asteroid (a minute or two, offline, one
# worker per core): runs/sweep-demo/ (results.csv, sweep.json, the heatmaps).
sweep-demo: setup
	$(VENV)/lib/ramp_bringup_scripts/sweep --config ramp_bringup_scripts/sweeps/hubrobo_alpha_period.yaml \
		--out runs/sweep-demo

# The container image built and run on this machine (not part of CI: it installs podman and
# bootstraps a base, minutes): docker/check.sh.
docker-check:
	bash docker/check.sh

clean:
	rm -rf $(VENV) runs $(addsuffix /build,$(PACKAGES))
