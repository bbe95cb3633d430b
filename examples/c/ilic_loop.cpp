// IDIM-ILIC driving the simulated TX40 from C++ through libidim (see ilic_loop.c for the C
// program and the options): the handles in RAII owners, the loop in a function, the same
// JSON line.
#include "alloc_count.h"
#include <idim.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace {

// An idim call that failed, with idim's message.
void check(IdimStatus s, const char *what) {
    if (s != IDIM_OK) throw std::runtime_error(std::string(what) + ": " + idim_last_error());
}

template <typename T, void (*Free)(T *)> struct Deleter {
    void operator()(T *p) const { Free(p); }
};
using Scenario = std::unique_ptr<IdimScenario, Deleter<IdimScenario, idim_scenario_free>>;
using Robot = std::unique_ptr<IdimRobot, Deleter<IdimRobot, idim_robot_free>>;
using Ilic = std::unique_ptr<IdimIlic, Deleter<IdimIlic, idim_ilic_free>>;
using Updater = std::unique_ptr<IdimUpdater, Deleter<IdimUpdater, idim_updater_free>>;
using Model = std::unique_ptr<IdimModel, Deleter<IdimModel, idim_model_free>>;
using Ctc = std::unique_ptr<IdimCtc, Deleter<IdimCtc, idim_ctc_free>>;

template <typename H, typename F> H make(F f, const char *what) {
    typename H::pointer p = nullptr;
    check(f(&p), what);
    return H(p);
}

struct Options {
    double rate = 1000.0, seconds = 60.0;
    std::string scenario = "examples/c/tx40_ilic.toml";
    bool pace = false;
};

Options parse(int argc, char **argv) {
    Options o;
    for (int i = 1; i < argc; i++) {
        std::string a = argv[i];
        bool value = i + 1 < argc;
        if (a == "--rate" && value) o.rate = std::stod(argv[++i]);
        else if (a == "--seconds" && value) o.seconds = std::stod(argv[++i]);
        else if (a == "--scenario" && value) o.scenario = argv[++i];
        else if (a == "--pace") o.pace = true;
        else throw std::runtime_error("usage: ilic_loop_cpp [--rate HZ] [--seconds S] [--scenario FILE] [--pace]");
    }
    if (!(o.rate > 0 && o.seconds > 0)) throw std::runtime_error("--rate and --seconds must be positive");
    return o;
}

double quantile(const std::vector<double> &sorted, double p) {
    auto i = static_cast<size_t>(std::ceil(p * static_cast<double>(sorted.size())));
    return sorted[i == 0 ? 0 : i - 1];
}

using Clock = std::chrono::steady_clock;
double micros(Clock::duration d) { return std::chrono::duration<double, std::micro>(d).count(); }

int run(const Options &o) {
    auto scenario = make<Scenario>([&](IdimScenario **p) { return idim_scenario_load(o.scenario.c_str(), o.rate, o.seconds, p); }, "scenario");
    auto robot = make<Robot>([&](IdimRobot **p) { return idim_robot_new(scenario.get(), p); }, "robot");
    IdimIlic *ilic_raw = nullptr;
    IdimUpdater *updater_raw = nullptr;
    check(idim_ilic_from_scenario(scenario.get(), &ilic_raw, &updater_raw), "ilic");
    Ilic ilic(ilic_raw);
    Updater updater(updater_raw);
    auto model = make<Model>([&](IdimModel **p) { return idim_scenario_model(scenario.get(), p); }, "model");
    auto ctc = make<Ctc>([&](IdimCtc **p) { return idim_ctc_new(model.get(), 2.0 * M_PI * 60.0, 1.0, 30.0, o.rate, p); }, "ctc");
    check(idim_updater_start(updater.get()), "start");

    const size_t n = idim_model_dof(model.get()), p = idim_ilic_parameter_count(ilic.get());
    const auto steps = static_cast<size_t>(std::llround(o.seconds * o.rate));
    std::vector<double> q(n), tau(n), tau_ctc(n), qr(n), qdr(n), qddr(n), lat(steps), lat_ctc(steps);
    const double dt = 1.0 / o.rate;
    const auto start = Clock::now();
    for (size_t k = 0; k < steps; k++) {
        const double t = static_cast<double>(k) * dt;
        check(idim_robot_measure(robot.get(), q.data()), "measure");
        const auto waited = Clock::now();
        while (!o.pace && idim_ilic_update_overdue(ilic.get())) {
            if (Clock::now() - waited > std::chrono::seconds(20)) throw std::runtime_error("no update came back in 20 s");
            std::this_thread::yield();
        }
        check(idim_scenario_reference(scenario.get(), t, qr.data(), qdr.data(), qddr.data()), "reference");
        auto t0 = Clock::now();
        IdimStatus s_ctc = idim_ctc_step(ctc.get(), q.data(), qr.data(), qdr.data(), qddr.data(), tau_ctc.data());
        auto t1 = Clock::now();
        alloc_count_enable(1);
        auto t2 = Clock::now();
        IdimStatus s = idim_ilic_step(ilic.get(), t, q.data(), tau.data());
        auto t3 = Clock::now();
        alloc_count_enable(0);
        check(s_ctc, "ctc step");
        check(s, "ilic step");
        lat_ctc[k] = micros(t1 - t0);
        lat[k] = micros(t3 - t2);
        check(idim_robot_apply(robot.get(), tau.data()), "apply");
        if (o.pace) std::this_thread::sleep_until(start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>((k + 1) * dt)));
    }
    const double wall = std::chrono::duration<double>(Clock::now() - start).count();

    IdimCounts counts{};
    check(idim_ilic_counts(ilic.get(), &counts), "counts");
    std::vector<double> chi(p), truth(p);
    check(idim_ilic_parameters(ilic.get(), chi.data(), p), "parameters");
    check(idim_robot_parameters(robot.get(), ilic.get(), truth.data(), p), "truth");
    double err = 0, norm = 0;
    for (size_t i = 0; i < p; i++) {
        err += (chi[i] - truth[i]) * (chi[i] - truth[i]);
        norm += truth[i] * truth[i];
    }
    std::sort(lat.begin(), lat.end());
    std::sort(lat_ctc.begin(), lat_ctc.end());
    std::string allocs = "null", frees = "null";
    if (alloc_count_available()) {
        allocs = std::to_string(alloc_count_allocations());
        frees = std::to_string(alloc_count_frees());
    }
    std::printf("{\"language\": \"c++\", \"rate\": %g, \"seconds\": %g, \"paced\": %s, \"steps\": %zu, "
                "\"p50_us\": %.3f, \"p99_us\": %.3f, \"p999_us\": %.3f, \"max_us\": %.3f, "
                "\"ctc_p50_us\": %.3f, \"ctc_p999_us\": %.3f, \"ctc_max_us\": %.3f, "
                "\"updates\": %zu, \"windows_skipped\": %zu, \"updates_late\": %zu, "
                "\"allocations_on_control_thread\": %s, \"frees_on_control_thread\": %s, "
                "\"parameter_error_rel\": %.6e, \"wall_s\": %.3f}\n",
                o.rate, o.seconds, o.pace ? "true" : "false", steps, quantile(lat, 0.5), quantile(lat, 0.99),
                quantile(lat, 0.999), lat.back(), quantile(lat_ctc, 0.5), quantile(lat_ctc, 0.999), lat_ctc.back(),
                counts.swapped, counts.skipped, counts.late, allocs.c_str(), frees.c_str(), std::sqrt(err / norm), wall);
    return 0;
}

} // namespace

int main(int argc, char **argv) {
    try {
        return run(parse(argc, argv));
    } catch (const std::exception &e) {
        std::fprintf(stderr, "ilic_loop_cpp: %s\n", e.what());
        return 1;
    }
}
