/* IDIM-ILIC driving the simulated TX40 from C through libidim: the control loop's half
 * stepped on this thread, the windows solved on idim's worker thread, the plant stepped
 * through the same C API. Prints one JSON line: the step's latency percentiles, the CTC step
 * alone in the same run, the updates, the allocations counted on this thread during the
 * steps, and the final parameter error against the plant.
 *
 *   ilic_loop [--rate HZ] [--seconds S] [--scenario FILE] [--pace] [--fifo] [--chi-out FILE]
 *
 * Without --pace the loop runs as fast as it can and, where an update is due but its solve
 * has not come back, waits for it (outside the timed call): the run is then the real-time
 * run, reproducible, and its parameters equal `idim ilic FILE`'s at the same rate. With
 * --pace it sleeps to each period's start (real time; --fifo asks for SCHED_FIFO). */
#define _GNU_SOURCE
#include "alloc_count.h"
#include <idim.h>
#include <math.h>
#include <sched.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <time.h>

#define CHECK(call)                                                                            \
    do {                                                                                       \
        enum IdimStatus status_ = (call);                                                      \
        if (status_ != IDIM_OK) {                                                              \
            fprintf(stderr, "ilic_loop: %s: %s (status %d)\n", #call, idim_last_error(),       \
                    (int)status_);                                                             \
            return 1;                                                                          \
        }                                                                                      \
    } while (0)

struct options {
    double rate, seconds;
    const char *scenario, *chi_out;
    int pace, fifo;
};

static int parse(int argc, char **argv, struct options *o) {
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        int has_value = i + 1 < argc;
        if (!strcmp(a, "--rate") && has_value) o->rate = atof(argv[++i]);
        else if (!strcmp(a, "--seconds") && has_value) o->seconds = atof(argv[++i]);
        else if (!strcmp(a, "--scenario") && has_value) o->scenario = argv[++i];
        else if (!strcmp(a, "--chi-out") && has_value) o->chi_out = argv[++i];
        else if (!strcmp(a, "--pace")) o->pace = 1;
        else if (!strcmp(a, "--fifo")) o->fifo = 1;
        else {
            fprintf(stderr, "usage: ilic_loop [--rate HZ] [--seconds S] [--scenario FILE] [--pace] [--fifo] [--chi-out FILE]\n");
            return 1;
        }
    }
    if (!(o->rate > 0 && o->seconds > 0)) {
        fprintf(stderr, "ilic_loop: --rate and --seconds must be positive\n");
        return 1;
    }
    return 0;
}

static double now_us(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec * 1e6 + (double)t.tv_nsec * 1e-3;
}

static int by_value(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* The p-quantile of n sorted values (the smallest value with at least p n at or below). */
static double quantile(const double *sorted, size_t n, double p) {
    size_t i = (size_t)ceil(p * (double)n);
    return sorted[i == 0 ? 0 : i - 1];
}

static void sleep_until_us(double t_us) {
    struct timespec t = {(time_t)(t_us / 1e6), (long)(fmod(t_us, 1e6) * 1e3)};
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &t, NULL);
}

int main(int argc, char **argv) {
    struct options o = {1000.0, 60.0, "examples/c/tx40_ilic.toml", NULL, 0, 0};
    if (parse(argc, argv, &o)) return 1;
    if (o.fifo) {
        struct sched_param sp = {.sched_priority = 80};
        if (sched_setscheduler(0, SCHED_FIFO, &sp) || mlockall(MCL_CURRENT | MCL_FUTURE))
            fprintf(stderr, "ilic_loop: --fifo: SCHED_FIFO or mlockall refused; running without\n");
    }
    struct IdimScenario *scenario = NULL;
    struct IdimRobot *robot = NULL;
    struct IdimIlic *ilic = NULL;
    struct IdimUpdater *updater = NULL;
    struct IdimModel *model = NULL;
    struct IdimCtc *ctc = NULL;
    CHECK(idim_scenario_load(o.scenario, o.rate, o.seconds, &scenario));
    CHECK(idim_robot_new(scenario, &robot));
    CHECK(idim_ilic_from_scenario(scenario, &ilic, &updater));
    CHECK(idim_scenario_model(scenario, &model));
    /* The CTC alone, with the plant's parameters, timed beside the ILIC step. */
    CHECK(idim_ctc_new(model, 2.0 * M_PI * 60.0, 1.0, 30.0, o.rate, &ctc));
    CHECK(idim_updater_start(updater));

    size_t n = idim_model_dof(model), p = idim_ilic_parameter_count(ilic);
    size_t steps = (size_t)llround(o.seconds * o.rate);
    double *q = calloc(n, sizeof *q), *tau = calloc(n, sizeof *tau), *tau_ctc = calloc(n, sizeof *tau_ctc);
    double *qr = calloc(n, sizeof *qr), *qdr = calloc(n, sizeof *qdr), *qddr = calloc(n, sizeof *qddr);
    double *chi = calloc(p, sizeof *chi), *truth = calloc(p, sizeof *truth);
    double *lat = malloc(steps * sizeof *lat), *lat_ctc = malloc(steps * sizeof *lat_ctc);
    double timer_max = 0; /* the longest empty timed interval: this machine's own jitter */
    if (!q || !tau || !tau_ctc || !qr || !qdr || !qddr || !chi || !truth || !lat || !lat_ctc) {
        fprintf(stderr, "ilic_loop: out of memory\n");
        return 1;
    }

    double start = now_us();
    for (size_t k = 0; k < steps; k++) {
        double t = (double)k * (1.0 / o.rate); /* as idim's own loop: k T */
        CHECK(idim_robot_measure(robot, q));
        double waited = now_us();
        while (!o.pace && idim_ilic_update_overdue(ilic)) {
            if (now_us() - waited > 20e6) {
                fprintf(stderr, "ilic_loop: t = %.3f s: no update came back in 20 s\n", t);
                return 1;
            }
            sched_yield();
        }
        CHECK(idim_scenario_reference(scenario, t, qr, qdr, qddr));
        double e0 = now_us(), e1 = now_us();
        if (e1 - e0 > timer_max) timer_max = e1 - e0;
        double t0 = now_us();
        enum IdimStatus s_ctc = idim_ctc_step(ctc, q, qr, qdr, qddr, tau_ctc);
        double t1 = now_us();
        alloc_count_enable(1);
        double t2 = now_us();
        enum IdimStatus s = idim_ilic_step(ilic, t, q, tau);
        double t3 = now_us();
        alloc_count_enable(0);
        CHECK(s_ctc);
        CHECK(s);
        lat_ctc[k] = t1 - t0;
        lat[k] = t3 - t2;
        CHECK(idim_robot_apply(robot, tau));
        if (o.pace) sleep_until_us(start + (double)(k + 1) * 1e6 / o.rate);
    }
    double wall = (now_us() - start) * 1e-6;

    struct IdimCounts counts;
    CHECK(idim_ilic_counts(ilic, &counts));
    CHECK(idim_ilic_parameters(ilic, chi, p));
    CHECK(idim_robot_parameters(robot, ilic, truth, p));
    double err = 0, norm = 0;
    for (size_t i = 0; i < p; i++) {
        err += (chi[i] - truth[i]) * (chi[i] - truth[i]);
        norm += truth[i] * truth[i];
    }
    if (o.chi_out) {
        FILE *f = fopen(o.chi_out, "w");
        if (!f) {
            fprintf(stderr, "ilic_loop: %s: cannot write\n", o.chi_out);
            return 1;
        }
        fprintf(f, "{\"names\": [");
        for (size_t i = 0; i < p; i++) fprintf(f, "%s\"%s\"", i ? ", " : "", idim_ilic_parameter_name(ilic, i));
        fprintf(f, "], \"chi\": [");
        for (size_t i = 0; i < p; i++) fprintf(f, "%s%.17g", i ? ", " : "", chi[i]);
        fprintf(f, "]}\n");
        fclose(f);
    }
    char allocs[32] = "null", frees[32] = "null";
    if (alloc_count_available()) {
        snprintf(allocs, sizeof allocs, "%zu", alloc_count_allocations());
        snprintf(frees, sizeof frees, "%zu", alloc_count_frees());
    }
    qsort(lat, steps, sizeof *lat, by_value);
    qsort(lat_ctc, steps, sizeof *lat_ctc, by_value);
    printf("{\"language\": \"c\", \"rate\": %g, \"seconds\": %g, \"paced\": %s, \"steps\": %zu, "
           "\"p50_us\": %.3f, \"p99_us\": %.3f, \"p999_us\": %.3f, \"max_us\": %.3f, "
           "\"ctc_p50_us\": %.3f, \"ctc_p999_us\": %.3f, \"ctc_max_us\": %.3f, \"empty_max_us\": %.3f, "
           "\"updates\": %zu, \"windows_skipped\": %zu, \"updates_late\": %zu, "
           "\"allocations_on_control_thread\": %s, \"frees_on_control_thread\": %s, "
           "\"parameter_error_rel\": %.6e, \"wall_s\": %.3f}\n",
           o.rate, o.seconds, o.pace ? "true" : "false", steps, quantile(lat, steps, 0.5),
           quantile(lat, steps, 0.99), quantile(lat, steps, 0.999), lat[steps - 1],
           quantile(lat_ctc, steps, 0.5), quantile(lat_ctc, steps, 0.999), lat_ctc[steps - 1], timer_max,
           counts.swapped, counts.skipped, counts.late,
           allocs, frees,
           sqrt(err / norm), wall);

    idim_updater_free(updater);
    idim_ilic_free(ilic);
    idim_ctc_free(ctc);
    idim_model_free(model);
    idim_robot_free(robot);
    idim_scenario_free(scenario);
    free(q), free(tau), free(tau_ctc), free(qr), free(qdr), free(qddr), free(chi), free(truth);
    free(lat), free(lat_ctc);
    return 0;
}
