/* help.c — command synopses, option tables, help pages and the version
 * report (see help.h). Wording here is the reference for docs/rsmc.1. */
#include "help.h"

#include <stdlib.h>
#include <string.h>

#include "paths.h"

#include <OpenEXR/openexr_base.h>
#include <assimp/version.h>
#include <glslang/build_info.h>
#include <png.h>

/* From <spirv-tools/libspirv.h>, declared here: in C that header defines a
 * global (kDefaultMaxIdBound), which src/spirv_check.c's include already
 * does, and a second definition would not link. */
const char *spvSoftwareVersionString(void);

/* ---- the tables ------------------------------------------------------------ */

static const rs_help_opt gen_opts[] = {
    {"VARIANT.ini", "variant parameters, INI with [sections] or dotted keys (SPEC 4)", "none: the defaults"},
    {"--preset NAME", "apply a named preset after the INI: seed (the source report) or fast (seed at quarter-resolution indirect, half-resolution ssao and blur, packed RSM gather, 16 PCSS blocker samples)", "none"},
    {"--set KEY=VALUE", "set one parameter after the preset; repeatable (up to 256)", "none"},
    {"--mode baked|dynamic|spec", "bake parameters into the shaders, read them from a buffer, or make them specialization constants (vk, gl-spirv)", "baked"},
    {"--glsl 450|410", "also emit GLSL 4.10 sources (glsl410/) with 410", "450"},
    {"-O", "run the SPIR-V optimizer on the emitted SPIR-V", "off"},
    {"--cache DIR", "content-addressed cache of generated variants", "$XDG_CACHE_HOME/rsmc or ~/.cache/rsmc"},
    {"--no-cache", "neither read nor write the cache", "off"},
    {"--sweep KEY=V1,V2,...", "generate the cross product of the values into v000/, v001/...; repeatable (up to 8)",
     "none"},
    {"-o DIR", "output folder (staged: written whole or not at all)", "required"},
    {"--poisson N", "print one Poisson disk set of N points (1..1024) as CSV, with its figures", "off"},
    {"--seed S", "the seed of --poisson (0..4294967295)", "1"},
    {"--quiet", "no progress line for --sweep on a terminal", "off"},
    {"-h, --help", "print this help", ""},
};

static const rs_help_opt run_opts[] = {
    {"SCENE", "scene INI or model file; a path that exists wins, else a bundled scene name (cornell, bunny...)",
     "required"},
    {"--shaders DIR", "the output folder of rsmc gen", "required"},
    {"--backend gl|vk|gl-spirv|null", "OpenGL from GLSL, Vulkan, OpenGL from SPIR-V, or no driver at all",
     "required"},
    {"-W W", "image width in pixels", "the scene's width"},
    {"-H H", "image height in pixels", "the scene's height"},
    {"--frames N", "render one warm-up and N timed frames (1..100000) and print GPU times per pass and the wall time per frame", "1"},
    {"--validate", "vk: Khronos validation layer; any message fails the run", "off"},
    {"--inputs-from RUN", "take the scene passes' outputs from RUN, render the rest", "none"},
    {"--glsl 450|410", "gl only: load the GLSL 4.10 sources of gen --glsl 410", "450"},
    {"-o DIR", "run folder (staged: written whole or not at all)", "required"},
    {"--quiet", "no progress line for --frames on a terminal", "off"},
    {"-h, --help", "print this help", ""},
};

static const rs_help_opt diff_opts[] = {
    {"RUN_A RUN_B", "the two run folders to compare, attachment by attachment", "required"},
    {"-o DIR", "write heatmaps, diff.json and report.html there", "none: summary only"},
    {"--tolerances FILE.ini", "override the per-attachment tolerances", "built-in tolerances"},
    {"--same", "demand bit-identical runs", "off"},
    {"-h, --help", "print this help", ""},
};

static const rs_help_opt ref_opts[] = {
    {"RUN", "the run folder whose ssao, blur and lighting are recomputed on the CPU", "required"},
    {"-o DIR", "write the CPU images, heatmaps, ref.json and report.html there", "none: summary only"},
    {"--full", "compare every pixel", "every pixel up to 256x256, else sampled"},
    {"--samples N", "number of sampled pixels (1..100000000)", "4096"},
    {"--seed S", "seed of the pixel sample (0..100000000)", "1"},
    {"--tolerances FILE.ini", "override the per-attachment tolerances", "built-in tolerances"},
    {"-h, --help", "print this help", ""},
};

static const rs_help_opt bench_opts[] = {
    {"--quick",
     "a short bench: one size (64x64), one round, Cornell box only, rsm.size 128 where a size is set, a 2x2 gen "
     "sweep, no sample or triangle sweeps",
     "off (the full bench, ~15-25 min on 2 cores)"},
    {"--gen-only", "time the generator only (gen and, but with --quick, sweep)", "off"},
    {"--only LIST",
     "run only these sections, comma-separated: gen, sweep, sizes, baked, formats, probes, samples, triangles, "
     "presets, modes, hand (baked and fast vs the hand-written baseline tests/data/hand, or "
     "$RSMC_HAND_TEMPLATES)",
     "every section"},
    {"-o DIR", "where bench.json and bench.md go", "build/bench"},
    {"--quiet", "no progress line on a terminal", "off"},
    {"-h, --help", "print this help", ""},
};

static const rs_help_opt truth_opts[] = {
    {"RUN", "the run folder (its G-buffer, lighting.indirect and scene)", "required"},
    {"-o DIR", "write truth.exr, truth.json, truth.png and error.png there", "none: summary only"},
    {"--spp N", "cosine-weighted rays per pixel (1..1000000)", "64"},
    {"--seed S", "seed of the per-pixel random streams (0..1000000000)", "1"},
    {"--no-visibility", "also score SPEC's sum over every RSM texel (no visibility between x and y)", "off"},
    {"-h, --help", "print this help", ""},
};

static const rs_help_opt tune_opts[] = {
    {"SCENE", "a scene INI, a model or a bundled scene name", "required"},
    {"-o DIR", "where tune.json, tune.md, pareto.svg and best.ini go", "required"},
    {"--backend gl|vk", "the backend the variants are timed on", "gl"},
    {"--size N", "image width and height", "256"},
    {"--budget-ms T", "best.ini: the most accurate variant at most T ms a frame", "the seed preset's time"},
    {"--target-db Q", "best.ini: the fastest variant at Q dB PSNR or better", "off"},
    {"--spp N", "rays per pixel of the truth", "128"},
    {"--rounds R", "alternating timing rounds per variant (median)", "3"},
    {"--quick", "a 4-variant sweep (tests)", "off (24 variants)"},
    {"-h, --help", "print this help", ""},
};

static const rs_help_opt matrix_opts[] = {
    {"MATRIX.ini", "the matrix: variants, scenes, backends, sizes, modes, comparisons (docs/SCALE.md)", "required"},
    {"-o DIR", "where build.ninja, plan.json and (after ninja) the summary go", "required"},
    {"--shard K/N", "write the graph of shard K of N only (also TEST_SHARD_INDEX / TEST_TOTAL_SHARDS)", "all jobs"},
    {"--only GROUP", "only that group of jobs: a scene/variant or a [compare] section (repeatable)", "all"},
    {"--update-golden BACKEND", "store that backend's runs (comma-separated list) as the golden set", "off"},
    {"-h, --help", "print this help", ""},
};

typedef struct help_cmd {
    const char *name;
    const char *synopsis; /* compact, for usage errors */
    const char *usage;    /* the help page's usage lines */
    const char *summary;
    const char *brief; /* for the top-level list */
    const rs_help_opt *opts;
    int n_opts;
} help_cmd;

#define OPTS(a) a, (int)RS_COUNT(a)
static const help_cmd cmds[] = {
    {"gen", "rsmc gen [VARIANT.ini] [--preset seed|fast] [--set key=value]... [--mode baked|dynamic|spec] [--glsl 450|410] "
            "[-O] [--cache DIR|--no-cache] [--sweep key=v1,v2]... [--quiet] -o DIR",
     "rsmc gen [VARIANT.ini] [--preset NAME] [--set KEY=VALUE]... [--mode baked|dynamic|spec]\n"
     "         [--glsl 450|410] [-O] [--cache DIR | --no-cache] [--sweep KEY=V1,V2,...]... [--quiet] -o DIR\n"
     "rsmc gen --poisson N [--seed S]",
     "Bakes the variant's parameters into the GLSL templates and writes GLSL, Vulkan SPIR-V,\n"
     "GL SPIR-V (validated) and manifest.json into DIR.",
     "generate the shaders and manifest of a variant (or a --sweep of variants)", OPTS(gen_opts)},
    {"run", "rsmc run --shaders DIR --backend gl|vk|gl-spirv|null SCENE [-W w] [-H h] [--frames N] [--validate] "
            "[--inputs-from RUN] [--glsl 450|410] [--quiet] -o DIR",
     "rsmc run --shaders DIR --backend gl|vk|gl-spirv|null SCENE [-W W] [-H H]\n"
     "         [--frames N] [--validate] [--inputs-from RUN] [--glsl 450|410] [--quiet] -o DIR",
     "Renders the manifest's passes headless and saves every attachment of every pass\n"
     "(EXR, PNG previews, overview.png, run.json) into DIR.",
     "render a scene headless on OpenGL, Vulkan or the null backend", OPTS(run_opts)},
    {"diff", "rsmc diff RUN_A RUN_B [-o DIR] [--tolerances FILE.ini] [--same]",
     "rsmc diff RUN_A RUN_B [-o DIR] [--tolerances FILE.ini] [--same]",
     "Compares two runs attachment by attachment; exit 1 when a pass is over tolerance.",
     "compare two runs (report.html, heatmaps)", OPTS(diff_opts)},
    {"ref", "rsmc ref RUN [-o DIR] [--full | --samples N] [--seed S] [--tolerances FILE.ini]",
     "rsmc ref RUN [-o DIR] [--full | --samples N] [--seed S] [--tolerances FILE.ini]",
     "Recomputes ssao, blur and lighting on the CPU from RUN's own inputs and compares;\n"
     "exit 1 when a pass is over tolerance.",
     "check a run's shaders against a CPU reference", OPTS(ref_opts)},
    {"bench", "rsmc bench [--quick] [--gen-only | --only LIST] [--quiet] [-o DIR]",
     "rsmc bench [--quick] [--gen-only | --only LIST] [--quiet] [-o DIR]",
     "Times the generator and every pass per backend, image size, sample and triangle count,\n"
     "--preset seed vs fast, --mode baked vs spec vs dynamic and the gen sweep in both modes;\n"
     "writes DIR/bench.json and DIR/bench.md.",
     "time the generator and every pass", OPTS(bench_opts)},
    {"truth", "rsmc truth RUN [-o DIR] [--spp N] [--seed S] [--no-visibility]",
     "rsmc truth RUN [-o DIR] [--spp N] [--seed S] [--no-visibility]",
     "Ray-traces (Embree) the exact one-bounce irradiance of RUN's scene at every lit G-buffer\n"
     "pixel and scores the run's indirect term (lighting.indirect) against it (docs/TRUTH.md).",
     "a ray-traced one-bounce ground truth for a run", OPTS(truth_opts)},
    {"tune", "rsmc tune SCENE [--backend gl|vk] [--size N] [--budget-ms T | --target-db Q] [--spp N] [--rounds R] "
             "[--quick] -o DIR",
     "rsmc tune SCENE [--backend gl|vk] [--size N] [--budget-ms T | --target-db Q]\n"
     "          [--spp N] [--rounds R] [--quick] -o DIR",
     "Sweeps rsm.samples, rsm.radius and rsm.weighting, times each variant and scores it\n"
     "against one truth of the scene; writes the Pareto front and best.ini.",
     "the cheapest variant for a time budget or a quality target", OPTS(tune_opts)},
    {"matrix", "rsmc matrix MATRIX.ini [--shard K/N] [--only GROUP]... [--update-golden BACKEND] -o DIR",
     "rsmc matrix MATRIX.ini [--shard K/N] [--only GROUP]... [--update-golden BACKEND[,...]] -o DIR\n"
     "rsmc matrix --merge DIR... -o OUT     merge the summaries of shard folders into one\n"
     "rsmc matrix --summarize DIR          summary.json, junit.xml, summary.html (the last edge)\n"
     "rsmc matrix --job ... | --store-golden ...   the other edges of build.ninja (internal)",
     "Writes the equivalence matrix (variants x scenes x backends x sizes x modes, the pairs to\n"
     "compare, goldens) as DIR/build.ninja; `ninja -C DIR` runs it and merges the results.",
     "the equivalence suite as a Ninja build graph, shardable", OPTS(matrix_opts)},
};
#undef OPTS

static const help_cmd *find_cmd(const char *name)
{
    for (size_t i = 0; name && i < RS_COUNT(cmds); i++)
        if (!strcmp(cmds[i].name, name))
            return &cmds[i];
    return NULL;
}

const char *rs_help_synopsis(const char *cmd)
{
    const help_cmd *c = find_cmd(cmd);
    return c ? c->synopsis : NULL;
}

int rs_help_options(const char *cmd, const rs_help_opt **opts)
{
    const help_cmd *c = find_cmd(cmd);
    *opts = c ? c->opts : NULL;
    return c ? c->n_opts : 0;
}

/* ---- printing ----------------------------------------------------------------- */

/* TEXT with every line after the first indented by INDENT. */
static void put_indented(FILE *f, const char *text, const char *indent)
{
    for (const char *p = text; *p; p++) {
        fputc(*p, f);
        if (*p == '\n')
            fputs(indent, f);
    }
}

static void print_cmd(FILE *f, const help_cmd *c)
{
    fputs("usage: ", f);
    put_indented(f, c->usage, "       ");
    fprintf(f, "\n\n%s\n\noptions:\n", c->summary);
    for (int i = 0; i < c->n_opts; i++) {
        const rs_help_opt *o = &c->opts[i];
        fprintf(f, "  %-32s %s", o->flag, o->text);
        if (o->def[0])
            fprintf(f, " [%s%s]", strcmp(o->def, "required") ? "default: " : "", o->def);
        fputc('\n', f);
    }
    fputs("\nMore: rsmc help, man rsmc.\n", f);
}

static void print_top(FILE *f)
{
    fputs("usage: rsmc COMMAND [OPTIONS]   (rsmc help COMMAND or rsmc COMMAND --help for its options)\n\n"
          "commands:\n", f);
    for (size_t i = 0; i < RS_COUNT(cmds); i++)
        fprintf(f, "  %-22s %s\n", cmds[i].name, cmds[i].brief);
    fputs("  help [COMMAND]         this help, or a command's options and defaults\n"
          "  help scenes            the bundled scenes that can load, with their files\n"
          "  --version              rsmc's version and the library versions it was built with\n"
          "\n"
          "A typical session (cornell is the bundled Cornell box):\n"
          "  rsmc gen --preset seed -o shaders\n"
          "  rsmc run --shaders shaders --backend gl cornell -o gl\n"
          "  rsmc run --shaders shaders --backend vk cornell -o vk\n"
          "  rsmc diff gl vk -o diff          # diff/report.html\n"
          "\n"
          "environment:\n"
          "  RSMC_TEMPLATES=DIR       templates folder [default: PREFIX/share/rsmc/templates, or ../templates\n"
          "                           next to the executable, or ./templates]\n"
          "  RSMC_HAND_TEMPLATES=DIR  bench's hand-written baseline [default: tests/data/hand beside the\n"
          "                           executable's folder, or ./tests/data/hand]\n"
          "  RSMC_SCENES=DIR          models named $RSMC_SCENES/... in scene INIs [default: ../shared/scenes\n"
          "                           found upwards from the INI's folder]\n"
          "  XDG_CACHE_HOME=DIR       gen's cache is $XDG_CACHE_HOME/rsmc [default: ~/.cache/rsmc]\n"
          "  RSMC_VERBOSE=1           log cache hits and other details to stderr [default: off]\n"
          "  RSMC_VK_VALIDATE=1       vk: validate every device, as --validate [default: off]\n"
          "  RSMC_NULL_DELAY_MS=N     null backend sleeps N ms per pass, for tests [default: 0]\n"
          "  RSMC_IMPORT_TIMEOUT_S=S  a model is imported in a child process, killed after S seconds\n"
          "                           [default: 120]\n"
          "  RSMC_IMPORT_MEMORY_MB=N  memory that child may take, MiB; 0 no limit [default: 3/4 of memory]\n"
          "  RSMC_IMPORT_INPROCESS=1  import in the rsmc process instead, for a debugger [default: off]\n"
          "\n"
          "exit status: 0 success (diff, ref: within tolerance), 1 diff/ref over tolerance,\n"
          "2 bad input or error (one line on stderr naming the file, key and value).\n",
          f);
}

/* `rsmc help scenes`: each bundled name whose model is there and the file
 * it stands for, one a line (the bash completion reads the first column of
 * the indented lines), then one unindented line naming the scenes whose
 * models are not there and how to add them. */
static void print_scenes(FILE *f)
{
    char *names = rs_scene_names(RS_SCENES_LOADABLE);
    fputs("bundled scenes (rsmc run ... NAME; a path that exists wins over a name):\n", f);
    for (char *tok = names, *end; *tok; tok = end) {
        end = strstr(tok, ", ");
        if (end) {
            *end = 0;
            end += 2;
        } else {
            end = tok + strlen(tok);
        }
        char *path = NULL;
        if (rs_scene_find(tok, &path) == RS_OK)
            fprintf(f, "  %-12s %s\n", tok, path);
        free(path);
    }
    free(names);
    char *missing = rs_scene_names(RS_SCENES_MISSING);
    char *dir = rs_data_dir("scenes", "cornell-box/cornell.ini");
    if (*missing)
        fprintf(f,
                "not listed, their models are not here: %s (set RSMC_SCENES=DIR, the folder that holds "
                "the shared scene models; %s/README.md)\n",
                missing, dir ? dir : "scenes");
    free(dir);
    free(missing);
}

rs_result rs_help_print(FILE *f, const char *cmd)
{
    if (!cmd) {
        print_top(f);
        return RS_OK;
    }
    if (!strcmp(cmd, "scenes")) {
        print_scenes(f);
        return RS_OK;
    }
    const help_cmd *c = find_cmd(cmd);
    if (!c)
        return RS_ERR;
    print_cmd(f, c);
    return RS_OK;
}

/* ---- version ------------------------------------------------------------------ */

void rs_version_print(FILE *f)
{
    int em = 0, en = 0, ep = 0;
    const char *extra = NULL;
    exr_get_library_version(&em, &en, &ep, &extra);
    fprintf(f, "rsmc %s\n", RS_VERSION);
    /* glslang 12 has no run-time version call in its C API: the headers'. */
    fprintf(f, "glslang %d.%d.%d%s (headers)\n", GLSLANG_VERSION_MAJOR, GLSLANG_VERSION_MINOR,
            GLSLANG_VERSION_PATCH, GLSLANG_VERSION_FLAVOR);
    fprintf(f, "SPIRV-Tools %s\n", spvSoftwareVersionString());
    fprintf(f, "assimp %u.%u.%u\n", aiGetVersionMajor(), aiGetVersionMinor(), aiGetVersionPatch());
    fprintf(f, "OpenEXR %d.%d.%d%s\n", em, en, ep, extra ? extra : "");
    fprintf(f, "libpng %s\n", png_get_libpng_ver(NULL));
}
