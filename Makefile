# dnd: the two set-up commands (make demo, make test) and developer habits.
BUILD_DIR ?= build
BUILD_TYPE ?= Release
JOBS ?= $(shell nproc)
CMAKE_FLAGS ?=
DND_FOLDERS ?= util;pack;core;core_io;synth;ingest;metrics;benchmark;reports;model
CTEST_FLAGS ?=
FUZZ_SECONDS ?= 60
FUZZ_TARGETS ?=

.PHONY: all deps configure build demo test test-fast fuzz format lint clean

all: build

deps:
	@bash scripts/install-deps.sh

configure: deps
	@cmake -S . -B $(BUILD_DIR) -G Ninja -DCMAKE_BUILD_TYPE=$(BUILD_TYPE) \
	  "-DDND_FOLDERS=$(DND_FOLDERS)" $(CMAKE_FLAGS) > /dev/null

build: configure
	@cmake --build $(BUILD_DIR) -j $(JOBS)

# The demo prints its report's path; a screenshot of the report's first screen goes beside it
# (when chromium-headless-shell is installed: scripts/install-deps.sh).
demo: build
	$(BUILD_DIR)/bin/dnd demo --out runs/demo
	@if command -v chromium-headless-shell >/dev/null && [ -f runs/demo/report/index.html ]; then \
	  chromium-headless-shell --no-sandbox --disable-gpu --hide-scrollbars --window-size=1280,900 \
	    --screenshot=$(CURDIR)/runs/demo/report/first_screen.png \
	    file://$(CURDIR)/runs/demo/report/index.html >/dev/null 2>&1 && \
	  echo "report: $(CURDIR)/runs/demo/report/index.html" && \
	  echo "screenshot: $(CURDIR)/runs/demo/report/first_screen.png"; fi

test: build
	cd $(BUILD_DIR) && ctest --output-on-failure -j $(JOBS) $(CTEST_FLAGS)

# The same without tests labelled "slow" (COLMAP runs, long generator checks).
test-fast: build
	cd $(BUILD_DIR) && ctest --output-on-failure -j $(JOBS) -LE slow $(CTEST_FLAGS)

# Every reader's libFuzzer harness (clang, ASan + UBSan, build-fuzz/) for FUZZ_SECONDS each.
fuzz: deps
	@bash scripts/fuzz.sh $(FUZZ_SECONDS) $(FUZZ_TARGETS)

PROJECT_SOURCES = $(shell git ls-files -- '*.cc' '*.h')

format:
	clang-format -i $(PROJECT_SOURCES)

lint: configure
	clang-format --dry-run -Werror $(PROJECT_SOURCES)
	clang-tidy -p $(BUILD_DIR) --quiet $(filter-out model/%,$(filter %.cc,$(PROJECT_SOURCES)))

clean:
	rm -rf $(BUILD_DIR)
