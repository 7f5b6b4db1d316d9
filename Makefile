# rsmc — see README.md. Outputs go under build/ (or $(BUILD)).
BUILD   ?= build
CC      ?= cc
WERROR  ?= 0
SAN     ?=
OPT     ?= -O2
# V=1 prints every compiler command line; by default one "CC file" line each
V       ?= 0
ifeq ($(V),1)
Q       :=
say      = @true
else
Q       := @
say      = @printf '  %-6s %s\n' $(1) $(2)
endif
# make install PREFIX=/usr/local DESTDIR= (docs/rsmc.1, README "Install")
PREFIX  ?= /usr/local
DESTDIR ?=

PKGS    := glslang SPIRV-Tools assimp OpenEXR libpng libcjson inih libxxhash egl opengl
WARN    := -Wall -Wextra -Wpedantic -Wshadow -Wstrict-prototypes -Wformat=2 \
           -Wno-unused-parameter -Wno-missing-field-initializers
ifeq ($(WERROR),1)
WARN    += -Werror
endif
CPPFLAGS := -D_DEFAULT_SOURCE -D_XOPEN_SOURCE=700 -I. -Isrc -Igen -Iruntime \
            -I/usr/include/stb -I/usr/include/OpenEXR
CFLAGS  := -std=c11 $(OPT) -g $(WARN) $(SAN) -pthread
LDLIBS  := -lSPIRV -lglslang-default-resource-limits -lglslang -lMachineIndependent \
           -lOSDependent -lGenericCodeGen -lOGLCompiler -lSPIRV-Tools-opt -lSPIRV-Tools \
           -lassimp -lOpenEXRCore-3_1 -lpng16 -lcjson -linih -lxxhash \
           -lEGL -lOpenGL -ldl -lm -lpthread -lstdc++
TEST_LDLIBS := -lcmocka

LIB_SRC := $(sort $(wildcard src/*.c gen/*.c runtime/*.c))
LIB_SRC := $(filter-out src/main.c,$(LIB_SRC))
LIB_OBJ := $(LIB_SRC:%.c=$(BUILD)/obj/%.o)
TEST_SRC := $(sort $(wildcard tests/test_*.c))
TEST_BIN := $(TEST_SRC:tests/%.c=$(BUILD)/tests/%)
FUZZ_SRC := $(sort $(wildcard tests/fuzz/fuzz_*.c))

.PHONY: all deps demo install uninstall test asan tsan tsan-run bench fuzz fuzz-run fuzz-campaign fuzz-seeds \
        test-asan-run format-check check-layers clean tests
all: deps $(BUILD)/rsmc

deps:
	@bash scripts/deps.sh

# order-only: with -j the packages are installed before anything compiles
$(BUILD)/obj/%.o: %.c | deps
	@mkdir -p $(dir $@)
	$(call say,CC,$<)
	$(Q)$(CC) $(CPPFLAGS) $(CFLAGS) -MMD -MP -c $< -o $@

$(BUILD)/librsmc.a: $(LIB_OBJ)
	@rm -f $@
	$(call say,AR,$@)
	$(Q)ar rcs $@ $^

$(BUILD)/rsmc: $(BUILD)/obj/src/main.o $(BUILD)/librsmc.a
	$(call say,LD,$@)
	$(Q)$(CC) $(CFLAGS) -Wl,--build-id=sha1 $^ -o $@ $(LDLIBS)

$(BUILD)/tests/%: tests/%.c $(BUILD)/librsmc.a
	@mkdir -p $(dir $@)
	$(call say,CC,$@)
	$(Q)$(CC) $(CPPFLAGS) $(CFLAGS) $< -o $@ $(BUILD)/librsmc.a $(LDLIBS) $(TEST_LDLIBS)

# the fuzz targets, with a plain main() for replaying corpora in `make test`
REPLAY_BIN := $(FUZZ_SRC:tests/fuzz/%.c=$(BUILD)/replay/%)
$(BUILD)/replay/%: tests/fuzz/%.c tests/fuzz/driver.c $(BUILD)/librsmc.a
	@mkdir -p $(dir $@)
	$(call say,CC,$@)
	$(Q)$(CC) $(CPPFLAGS) $(CFLAGS) $< tests/fuzz/driver.c -o $@ $(BUILD)/librsmc.a $(LDLIBS)

tests: $(BUILD)/rsmc $(TEST_BIN) $(REPLAY_BIN)

test: deps tests
	@BUILD=$(BUILD) bash tests/run_tests.sh

asan:
	@bash scripts/deps.sh
	$(MAKE) BUILD=build-asan OPT=-O1 SAN="-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined" test-asan-run

# intercept_tls_get_addr=0: with it on, LeakSanitizer's stop-the-world
# tracer crashed at exit ("Tracer caught signal 11", addr 0xe08) in some
# builds of `rsmc run --backend gl` (it walks the driver threads' dynamic
# TLS); the leak check itself still runs.
test-asan-run: tests
	@BUILD=$(BUILD) RSMC_ASAN=1 \
	 ASAN_OPTIONS=detect_leaks=1:abort_on_error=0 \
	 LSAN_OPTIONS=suppressions=$(CURDIR)/tests/lsan.supp:print_suppressions=0:intercept_tls_get_addr=0 \
	 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
	 bash tests/run_tests.sh

# ThreadSanitizer (gcc): gen --sweep's worker pool (tests/cli/sweep_threads.sh)
# and rs_error/rs_warn from many threads (tests/test_util.c). A race makes the
# process exit 66, which fails its checks and the target; tests/tsan.supp
# lists the reports inside libraries we do not build.
tsan:
	@bash scripts/deps.sh
	$(MAKE) BUILD=build-tsan CC=gcc OPT=-O1 SAN="-fsanitize=thread" tsan-run

tsan-run: $(BUILD)/rsmc $(BUILD)/tests/test_util $(BUILD)/tests/test_dynlib
	@BUILD=$(BUILD) \
	 TSAN_OPTIONS=halt_on_error=1:exitcode=66:second_deadlock_stack=1:suppressions=$(CURDIR)/tests/tsan.supp \
	 bash tests/run_tests.sh test_util test_dynlib cli_sweep_threads

demo: all
	@bash scripts/demo.sh $(BUILD)

bench: all
	@bash scripts/bench.sh $(BUILD)

# ---- install: the binary, its data (found from bin/../share/rsmc, src/paths.h),
# the man page and the bash completion; uninstall removes exactly these files
# and then the folders of share/rsmc if they are empty.
I_BIN   := $(DESTDIR)$(PREFIX)/bin
I_DATA  := $(DESTDIR)$(PREFIX)/share/rsmc
I_MAN   := $(DESTDIR)$(PREFIX)/share/man/man1
I_COMP  := $(DESTDIR)$(PREFIX)/share/bash-completion/completions
I_TMPL  := $(sort $(wildcard templates/*))
I_SCN   := $(sort $(wildcard scenes/*.ini scenes/README.md))
I_CBOX  := $(sort $(wildcard scenes/cornell-box/*))

install: all
	install -d $(I_BIN) $(I_DATA)/templates $(I_DATA)/scenes/cornell-box $(I_MAN) $(I_COMP)
	install -m 755 $(BUILD)/rsmc $(I_BIN)/rsmc
	install -m 644 $(I_TMPL) $(I_DATA)/templates
	install -m 644 $(I_SCN) $(I_DATA)/scenes
	install -m 644 $(I_CBOX) $(I_DATA)/scenes/cornell-box
	install -m 644 docs/rsmc.1 $(I_MAN)/rsmc.1
	install -m 644 scripts/rsmc.bash-completion $(I_COMP)/rsmc

uninstall:
	rm -f $(I_BIN)/rsmc $(I_MAN)/rsmc.1 $(I_COMP)/rsmc
	rm -f $(addprefix $(I_DATA)/,$(I_TMPL) $(I_SCN) $(I_CBOX))
	rmdir $(I_DATA)/templates $(I_DATA)/scenes/cornell-box $(I_DATA)/scenes $(I_DATA) 2>/dev/null || true

# libFuzzer targets (clang, ASan + UBSan): make fuzz FUZZ_SECONDS=N
FUZZ_SECONDS ?= 30
FUZZ_RUNS ?=
FUZZ_BIN := $(FUZZ_SRC:tests/fuzz/%.c=$(BUILD)/fuzz/%)
fuzz:
	@bash scripts/deps.sh
	$(MAKE) BUILD=build-fuzz CC=clang OPT=-O1 \
	  SAN="-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer" fuzz-run

$(BUILD)/fuzz/%: tests/fuzz/%.c $(BUILD)/librsmc.a
	@mkdir -p $(dir $@)
	$(call say,CC,$@)
	$(Q)$(CC) $(CPPFLAGS) $(CFLAGS) -fsanitize=fuzzer $< -o $@ $(BUILD)/librsmc.a $(LDLIBS)

fuzz-run: $(FUZZ_BIN)
	@BUILD=$(BUILD) FUZZ_SECONDS=$(FUZZ_SECONDS) FUZZ_RUNS=$(FUZZ_RUNS) bash scripts/fuzz.sh

# the campaign (not in CI, not in make test; hours on one core): every target
# FUZZ_RUNS executions, one at a time, then its corpus merged into
# tests/fuzz/campaign/TARGET; the table for docs/BAD_INPUT.md goes to
# build-fuzz/campaign.md. FUZZ_TARGETS="..." runs only those.
FUZZ_CAMPAIGN_RUNS ?= 1000000
fuzz-campaign:
	@bash scripts/deps.sh
	$(MAKE) BUILD=build-fuzz CC=clang OPT=-O1 FUZZ_RUNS=$(FUZZ_CAMPAIGN_RUNS) \
	  SAN="-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer" fuzz-run

# the generated seeds (tests/fuzz/corpus/*/gen-*, tests/fuzz/data/manifest/)
# from this build, templates/, scenes/ (scripts/fuzz_seeds.sh); make test's
# cli_fuzz_seeds fails until they are regenerated after a generator change
fuzz-seeds: $(BUILD)/rsmc
	@RSMC=$(CURDIR)/$(BUILD)/rsmc bash scripts/fuzz_seeds.sh

# the include layers of docs/DESIGN.md; `make test` runs it as tests/cli/layers.sh
check-layers:
	@bash scripts/check_layers.sh

format-check:
	clang-format --dry-run --Werror $(wildcard src/*.[ch] gen/*.[ch] runtime/*.[ch] tests/*.c)

clean:
	rm -rf $(BUILD) build-asan build-tsan build-fuzz

-include $(LIB_OBJ:.o=.d) $(BUILD)/obj/src/main.d
