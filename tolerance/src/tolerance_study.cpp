#include "caustic/tolerance_study.h"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "caustic/base/error.h"
#include "caustic/base/json_view.h"
#include "caustic/render/cpu_renderer.h"

namespace caustic {

namespace {

using Clock = std::chrono::steady_clock;

double seconds(Clock::time_point a, Clock::time_point b) {
    return std::chrono::duration<double>(b - a).count();
}

// A block of control points [i0, i1) x [j0, j1); the whole grid when i1 == 0.
struct Region {
    int i0 = 0, i1 = 0, j0 = 0, j1 = 0;
    bool contains(int i, int j) const {
        return i1 == 0 || (i >= i0 && i < i1 && j >= j0 && j < j1);
    }
};

// afterBatch asked the study to stop.
struct Stopped {};

// Every rank's records of a batch, `count` of them in trial order, into out[0, count): each
// rank's run of trials follows the previous rank's. A record travels as its trial and metrics.
void gatherRecords(const StudyRanks& ranks, const std::vector<TrialRecord>& mine, TrialRecord* out,
                   int count) {
    constexpr std::size_t kWidth = 1 + kMetricCount;
    std::vector<double> packed(mine.size() * kWidth), all;
    for (std::size_t i = 0; i < mine.size(); ++i) {
        packed[i * kWidth] = mine[i].trial;
        std::copy(mine[i].values.begin(), mine[i].values.end(), packed.begin() + i * kWidth + 1);
    }
    ranks.gather(packed, &all);
    CAUSTIC_CHECK_EQ(all.size(), std::size_t(count) * kWidth);
    for (int i = 0; i < count; ++i) {
        out[i].trial = static_cast<int>(all[i * kWidth]);
        std::copy(all.begin() + i * kWidth + 1, all.begin() + (i + 1) * kWidth,
                  out[i].values.begin());
    }
}

class TrialRunner {
  public:
    TrialRunner(Renderer& renderer, const ErrorFieldSampler& sampler,
                const std::vector<double>& nominal, const MetricEvaluator& eval,
                const ToleranceOptions& opt, const ToleranceProgress& progress, int total,
                ToleranceTiming* timing, const StudyControl& control, StudyJournal* journal)
        : r_(renderer),
          sampler_(sampler),
          nominal_(nominal),
          eval_(eval),
          progress_(progress),
          total_(total),
          timing_(timing),
          control_(control),
          journal_(journal) {
        const SurfaceGrid& g = renderer.grid();
        nc_ = std::size_t(g.parameterCount());
        pixels_ = std::size_t(renderer.scene().receiver.pixelCount());
        threads_ = opt.threads > 0 ? opt.threads : omp_get_max_threads();
        const std::size_t imageBytes = pixels_ * sizeof(double);
        batch_ =
            opt.batch > 0
                ? opt.batch
                : static_cast<int>(std::clamp<std::size_t>(
                      (std::size_t(256) << 20) / std::max<std::size_t>(1, imageBytes), 1, 256));
        // Timed batches start with one render per thread and grow to batchSeconds' worth.
        nextBatch_ = control.batchSeconds > 0 ? std::min(batch_, threads_) : batch_;
    }

    // The heights of trial `trial` at `precisionMm`, errors only inside `region`, and the
    // height error on the surface.
    void perturbed(double precisionMm, int trial, const Region& region, double* heights,
                   double* error, SurfaceError* se) const {
        const SurfaceGrid& g = sampler_.grid();
        sampler_.unitField(std::uint64_t(trial), error);
        // Every parameter of point (i, j): a facet's height and rises, else the one height.
        const std::size_t n = std::size_t(g.nx) * g.ny;
        for (std::size_t k = 0; k < nc_; ++k) {
            const int i = static_cast<int>(k % n % g.nx), j = static_cast<int>(k % n / g.nx);
            error[k] = region.contains(i, j) ? precisionMm * error[k] : 0.0;
            heights[k] = nominal_[k] + error[k];
        }
        *se = surfaceError(g, error);
    }

    // Renders and measures trials [first, first + count) at `precisionMm`, after taking those
    // an interrupted study recorded for this run. Throws Stopped when afterBatch says so.
    std::vector<TrialRecord> run(double precisionMm, int first, int count, const Region& region,
                                 const char* phase) {
        const std::size_t k = journal_->runs.size();
        journal_->runs.push_back(
            {precisionMm, first, region.i0, region.i1, region.j0, region.j1, {}});
        std::vector<TrialRecord>& out = journal_->runs.back().records;
        if (control_.resume && k < control_.resume->runs.size()) {
            const StudyJournal::Run& old = control_.resume->runs[k];
            const StudyJournal::Run& now = journal_->runs.back();
            const bool last = k + 1 == control_.resume->runs.size();
            const int n = static_cast<int>(old.records.size());
            if (old.precisionMm != now.precisionMm || old.first != now.first || old.i0 != now.i0 ||
                old.i1 != now.i1 || old.j0 != now.j0 || old.j1 != now.j1 || n > count ||
                (!last && n != count))
                throw InputError(control_.resumeFile, "/state/runs/" + std::to_string(k),
                                 "expected the run this study makes next (" +
                                     std::to_string(count) + " trials at " +
                                     std::to_string(precisionMm) + " mm from trial " +
                                     std::to_string(first) + "), got another one");
            out = old.records;
            if (n > 0) advance(n, phase);
        }
        const StudyRanks& ranks = control_.ranks;
        std::vector<double> heights, images, errors;
        std::vector<TrialRecord> mine;
        for (int b0 = static_cast<int>(out.size()); b0 < count;) {
            // This batch over every rank, and this rank's share of it: a run of trials.
            const int nb = static_cast<int>(
                std::min<std::int64_t>(std::int64_t(nextBatch_) * ranks.size, count - b0));
            const int m0 = b0 + static_cast<int>(std::int64_t(nb) * ranks.rank / ranks.size);
            const int m1 = b0 + static_cast<int>(std::int64_t(nb) * (ranks.rank + 1) / ranks.size);
            const int nm = m1 - m0;
            heights.resize(nm * nc_);
            errors.resize(nm * nc_);
            images.resize(nm * pixels_);
            std::vector<SurfaceError> se(nm);
            const auto t0 = Clock::now();
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads_)
            for (int b = 0; b < nm; ++b)
                perturbed(precisionMm, first + m0 + b, region, heights.data() + b * nc_,
                          errors.data() + b * nc_, &se[b]);
            const auto t1 = Clock::now();
            if (nm > 0) r_.render(heights.data(), nm, images.data());
            const auto t2 = Clock::now();
            mine.assign(nm, TrialRecord{});
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads_)
            for (int b = 0; b < nm; ++b) {
                TrialRecord& rec = mine[b];
                rec.trial = first + m0 + b;
                eval_.evaluate(images.data() + b * pixels_, &rec.values);
                rec.values[int(Metric::SurfaceRmsError)] = se[b].rmsMm;
                rec.values[int(Metric::SurfaceMaxError)] = se[b].maxMm;
            }
            const auto t3 = Clock::now();
            out.resize(b0 + nb);
            if (ranks.size > 1) {
                gatherRecords(ranks, mine, out.data() + b0, nb);
            } else {
                std::copy(mine.begin(), mine.end(), out.begin() + b0);
            }
            timing_->renderS += seconds(t1, t2);
            timing_->metricsS += seconds(t0, t1) + seconds(t2, t3);
            b0 += nb;
            advance(nb, phase);
            if (control_.batchSeconds > 0) {
                const double perTrial = seconds(t0, t3) / std::max(nm, 1);
                nextBatch_ = static_cast<int>(std::clamp(
                    control_.batchSeconds / std::max(perTrial, 1e-9), 1.0, double(batch_)));
                if (ranks.size > 1) nextBatch_ = ranks.broadcast(nextBatch_);  // rank 0's
            }
            bool go = !control_.afterBatch || control_.afterBatch(*journal_);
            if (ranks.size > 1) go = ranks.all(go);
            if (!go) throw Stopped{};
        }
        return out;
    }

    // One trial's heights and caustic.
    void renderOne(double precisionMm, int trial, std::vector<double>* heights, Image* image,
                   const char* phase) {
        const Scene& s = r_.scene();
        heights->resize(nc_);
        std::vector<double> error(nc_);
        SurfaceError se;
        perturbed(precisionMm, trial, Region{}, heights->data(), error.data(), &se);
        *image = Image(s.receiver.width, s.receiver.height);
        const auto t0 = Clock::now();
        r_.render(heights->data(), 1, image->pixels.data());
        timing_->renderS += seconds(t0, Clock::now());
        advance(1, phase);
    }

    void advance(int n, const char* phase) {
        done_ += n;
        timing_->renders += n;
        if (progress_) progress_(done_, total_, phase);
    }

  private:
    Renderer& r_;
    const ErrorFieldSampler& sampler_;
    const std::vector<double>& nominal_;
    const MetricEvaluator& eval_;
    ToleranceProgress progress_;
    int total_, done_ = 1;  // the nominal render comes first
    ToleranceTiming* timing_;
    const StudyControl& control_;
    StudyJournal* journal_;
    std::size_t nc_ = 0, pixels_ = 0;
    int threads_ = 1, batch_ = 1, nextBatch_ = 1;
};

void summarisePrecision(PrecisionResult* pr, const std::vector<Spec>& specs,
                        const MetricValues& nominal) {
    pr->summaries.resize(kMetricCount);
    for (int m = 0; m < kMetricCount; ++m) {
        std::vector<double> v(pr->trials.size());
        for (std::size_t t = 0; t < v.size(); ++t) v[t] = pr->trials[t].values[m];
        pr->summaries[m] = summarise(v, metricInfo(m).better, nominal[m]);
    }
    const int n = static_cast<int>(pr->trials.size());
    pr->passes.assign(specs.size() + 1, 0);
    for (const TrialRecord& t : pr->trials) {
        bool all = true;
        for (std::size_t s = 0; s < specs.size(); ++s) {
            const bool ok = specs[s].passes(t.values[int(specs[s].metric)]);
            pr->passes[s] += ok ? 1 : 0;
            all = all && ok;
        }
        pr->passes.back() += all ? 1 : 0;
    }
    pr->yields.clear();
    for (int k : pr->passes) pr->yields.push_back(wilsonInterval(k, n));
}

SensitivityMap sensitivityLayout(const SurfaceGrid& g, int regions) {
    SensitivityMap m;
    m.regionsX = std::min(regions, g.nx);
    m.regionsY = std::min(regions, g.ny);
    for (int a = 0; a <= m.regionsX; ++a) m.controlEdgesX.push_back(a * g.nx / m.regionsX);
    for (int b = 0; b <= m.regionsY; ++b) m.controlEdgesY.push_back(b * g.ny / m.regionsY);
    for (int a = 0; a <= m.regionsX; ++a) {
        const int i = m.controlEdgesX[a];
        m.xEdgesMm.push_back(a < m.regionsX ? g.controlXMm(i) - 0.5 * g.hxMm
                                            : g.controlXMm(g.nx - 1) + 0.5 * g.hxMm);
    }
    for (int b = 0; b <= m.regionsY; ++b) {
        const int j = m.controlEdgesY[b];
        m.yEdgesMm.push_back(b < m.regionsY ? g.controlYMm(j) - 0.5 * g.hyMm
                                            : g.controlYMm(g.ny - 1) + 0.5 * g.hyMm);
    }
    return m;
}

}  // namespace

void readToleranceSection(const nlohmann::json& scene, const std::string& file,
                          ToleranceOptions* o) {
    if (!scene.is_object() || !scene.contains("tolerance")) return;
    const detail::JsonView t(scene.at("tolerance"), file, "/tolerance");
    t.onlyKeys({"precision_mm", "model", "correlation_length_mm", "trials", "seed", "spec",
                "sweep_mm", "sweep_trials", "sensitivity_regions", "sensitivity_trials",
                "noise_floor_renders", "support_fraction", "metric_blur_px", "yield_goal",
                "samples_per_patch"});
    // The machine's model and precisions, as a robust design reads them too.
    const ToleranceModel m = readToleranceModel(scene, file);
    if (t.has("precision_mm")) o->precisionsMm = m.precisionsMm;
    if (t.has("model")) o->model.kind = m.model.kind;
    if (t.has("correlation_length_mm")) o->model.correlationLengthMm = m.model.correlationLengthMm;
    if (t.has("trials")) o->trials = static_cast<int>(t.at("trials").integer(1, 1000000));
    if (t.has("seed"))
        o->seed = static_cast<std::uint64_t>(t.at("seed").integer(0, 0x7FFFFFFFFFFFFFFFll));
    if (t.has("spec")) {
        const detail::JsonView s = t.at("spec");
        o->specs.clear();
        if (s.json().is_array() && s.json().size() > std::size_t(kMaxSpecs))
            s.fail("expected at most " + std::to_string(kMaxSpecs) + " specs, got " +
                   std::to_string(s.json().size()));
        if (s.json().is_array()) {
            for (std::size_t i = 0; i < s.json().size(); ++i)
                o->specs.push_back(parseSpec(s.at(i).string(), file, s.at(i).pointer()));
        } else {
            o->specs.push_back(parseSpec(s.string(), file, s.pointer()));
        }
    }
    if (t.has("sweep_mm")) {
        const detail::JsonView s = t.at("sweep_mm");
        if (!s.json().is_array()) s.fail("expected an array of precisions in mm > 0");
        if (s.json().size() > std::size_t(kMaxSweepPrecisions))
            s.fail("expected at most " + std::to_string(kMaxSweepPrecisions) +
                   " swept precisions, got " + std::to_string(s.json().size()));
        o->sweepMm.clear();
        for (std::size_t i = 0; i < s.json().size(); ++i)
            o->sweepMm.push_back(s.at(i).positive("a precision in mm > 0"));
    }
    if (t.has("sweep_trials"))
        o->sweepTrials = static_cast<int>(t.at("sweep_trials").integer(0, 1000000));
    if (t.has("sensitivity_regions"))
        o->sensitivityRegions = static_cast<int>(t.at("sensitivity_regions").integer(0, 64));
    if (t.has("sensitivity_trials"))
        o->sensitivityTrials = static_cast<int>(t.at("sensitivity_trials").integer(1, 1000));
    if (t.has("noise_floor_renders"))
        o->noiseFloorRenders = static_cast<int>(t.at("noise_floor_renders").integer(0, 64));
    if (t.has("support_fraction"))
        o->supportFraction = t.at("support_fraction").number(0, 1, "a fraction in [0, 1]");
    if (t.has("metric_blur_px"))
        o->metricBlurPx = t.at("metric_blur_px").number(0, 100, "a blur in pixels in [0, 100]");
    if (t.has("yield_goal")) o->yieldGoal = t.at("yield_goal").number(0, 1, "a yield in [0, 1]");
    if (t.has("samples_per_patch"))
        o->samplesPerPatch = static_cast<int>(t.at("samples_per_patch").integer(1, 1 << 24));
}

long long studyRenderCount(const ToleranceOptions& opt, const SurfaceGrid& grid) {
    const long long regionsX =
        opt.sensitivityRegions > 0 ? std::min(opt.sensitivityRegions, grid.nx) : 0;
    const long long regionsY =
        opt.sensitivityRegions > 0 ? std::min(opt.sensitivityRegions, grid.ny) : 0;
    const long long perStudy =
        opt.trials + 2ll + regionsX * regionsY * std::max(0, opt.sensitivityTrials);
    long long total = 1 + perStudy * static_cast<long long>(opt.precisionsMm.size());
    for (double p : opt.sweepMm) {
        long long reused = 0;
        for (double q : opt.precisionsMm)
            if (q == p) reused = std::min(opt.sweepTrials, opt.trials);
        total += opt.sweepTrials - reused;
    }
    return total;
}

void checkStudyBounds(const ToleranceOptions& opt, const SurfaceGrid& grid,
                      const std::string& file) {
    const long long n = studyRenderCount(opt, grid);
    if (n > kMaxStudyRenders)
        throw InputError(file, "/tolerance",
                         "expected a study of at most " + std::to_string(kMaxStudyRenders) +
                             " renders (trials and sensitivity trials per precision, and the "
                             "sweep), got " +
                             std::to_string(n));
}

std::vector<Spec> effectiveSpecs(const ToleranceOptions& o) {
    if (!o.specs.empty()) return o.specs;
    return {parseSpec("relrms_nominal<=0.1", "", "")};
}

namespace {

ToleranceResult runStudy(Renderer& renderer, const DesignFolder& design,
                         const ToleranceOptions& opt, const ToleranceProgress& progress,
                         const StudyControl& control) {
    const auto tStart = Clock::now();
    const Scene& scene = renderer.scene();
    const SurfaceGrid& grid = renderer.grid();
    CAUSTIC_CHECK_EQ(grid.nx, design.surface.nx());
    CAUSTIC_CHECK_EQ(grid.ny, design.surface.ny());
    CAUSTIC_CHECK_GE(opt.trials, 1);
    ToleranceResult res;
    res.options = opt;
    res.specs = effectiveSpecs(opt);
    res.primaryMetric = static_cast<int>(res.specs.front().metric);
    res.backend = renderer.name();
    res.samplesPerPatch = renderer.settings().samplesPerPatch;
    res.target = design.target;
    const std::vector<double>& nominal = design.surface.heightsMm();

    const int regionsX = opt.sensitivityRegions > 0 ? std::min(opt.sensitivityRegions, grid.nx) : 0;
    const long long renders = studyRenderCount(opt, grid);
    CAUSTIC_CHECK_LE(renders, kMaxStudyRenders);
    const int total = static_cast<int>(renders);

    // The nominal caustic, with the same renderer (and so the same samples) as every trial.
    res.nominal = Image(scene.receiver.width, scene.receiver.height);
    {
        const auto t0 = Clock::now();
        renderer.render(nominal.data(), 1, res.nominal.pixels.data());
        res.timing.renderS += seconds(t0, Clock::now());
        res.timing.renders = 1;
        if (progress) progress(1, total, "nominal");
    }
    {
        CpuRenderer cpu(scene, grid, renderer.settings(), opt.threads);
        res.sourceFluxW = cpu.incidentFluxW(nominal.data());
    }
    res.targetFluxW = res.target.sum() * scene.receiver.pixelAreaMm2();
    const MetricEvaluator eval(scene.receiver, res.nominal, res.target, res.sourceFluxW,
                               opt.supportFraction, opt.metricBlurPx);
    res.support = eval.support();
    eval.evaluate(res.nominal.pixels.data(), &res.nominalValues);
    res.nominalValues[int(Metric::SurfaceRmsError)] = 0;
    res.nominalValues[int(Metric::SurfaceMaxError)] = 0;

    // The noise floor: other samples, same surface (CPU; a few renders).
    StudyJournal journal;
    res.noiseFloor.fill(std::numeric_limits<double>::quiet_NaN());
    if (opt.noiseFloorRenders > 0 && control.resume && control.resume->haveNoiseFloor) {
        res.noiseFloor = control.resume->noiseFloor;
    } else if (opt.noiseFloorRenders > 0) {
        res.noiseFloor.fill(0.0);
        std::vector<double> img(scene.receiver.pixelCount());
        for (int k = 1; k <= opt.noiseFloorRenders; ++k) {
            RenderSettings other = renderer.settings();
            other.sampler = makeSamplerParams(Sampler::Jittered, other.samplesPerPatch,
                                              static_cast<std::uint32_t>(k));
            other.samplesPerPatch = other.sampler.samplesPerPatch;
            CpuRenderer cpu(scene, grid, other, opt.threads);
            cpu.render(nominal.data(), 1, img.data());
            MetricValues v{};
            eval.evaluate(img.data(), &v);
            for (int m = 0; m < kMetricCount; ++m)
                res.noiseFloor[m] += v[m] / opt.noiseFloorRenders;
        }
        res.noiseFloor[int(Metric::SurfaceRmsError)] = 0;
        res.noiseFloor[int(Metric::SurfaceMaxError)] = 0;
    }
    journal.haveNoiseFloor = opt.noiseFloorRenders > 0;
    journal.noiseFloor = res.noiseFloor;

    const ErrorFieldSampler sampler(grid, opt.model, opt.seed);
    TrialRunner runner(renderer, sampler, nominal, eval, opt, progress, total, &res.timing, control,
                       &journal);

    for (double p : opt.precisionsMm) {
        Study st;
        st.precisionMm = p;
        st.trials = runner.run(p, 0, opt.trials, Region{}, "trials");
        summarisePrecision(&st, res.specs, res.nominalValues);
        const MetricSummary& ps = st.summaries[res.primaryMetric];
        // Typical: the primary metric nearest its median (first among equals).
        double best = 0;
        for (std::size_t t = 0; t < st.trials.size(); ++t) {
            const double v = st.trials[t].values[res.primaryMetric];
            if (std::isnan(v)) continue;
            const double d = std::fabs(v - ps.p50);
            if (st.typicalTrial < 0 || d < best) {
                st.typicalTrial = static_cast<int>(t);
                best = d;
            }
        }
        if (st.typicalTrial < 0) st.typicalTrial = 0;
        st.worstTrial = ps.worstIndex >= 0 ? ps.worstIndex : 0;
        runner.renderOne(p, st.typicalTrial, &st.typicalHeightsMm, &st.typical, "typical trial");
        runner.renderOne(p, st.worstTrial, &st.worstHeightsMm, &st.worst, "worst trial");

        if (regionsX > 0) {
            SensitivityMap& m = st.sensitivity;
            m = sensitivityLayout(grid, opt.sensitivityRegions);
            for (int b = 0; b < m.regionsY; ++b)
                for (int a = 0; a < m.regionsX; ++a) {
                    const Region reg{m.controlEdgesX[a], m.controlEdgesX[a + 1], m.controlEdgesY[b],
                                     m.controlEdgesY[b + 1]};
                    const auto recs = runner.run(p, 0, opt.sensitivityTrials, reg, "sensitivity");
                    double mse = 0;
                    for (const TrialRecord& r : recs) mse += r.values[int(Metric::MseNominal)];
                    mse /= double(recs.size());
                    m.mseNominal.push_back(mse);
                    m.relRmsNominal.push_back(std::sqrt(mse) / eval.nominal().supportMeanWPerMm2);
                }
            double sum = 0;
            for (double v : m.mseNominal) sum += v;
            m.rssRelRmsNominal = std::sqrt(sum) / eval.nominal().supportMeanWPerMm2;
        }
        res.studies.push_back(std::move(st));
    }

    if (opt.sweepTrials > 0) {
        for (double p : opt.sweepMm) {
            PrecisionResult pr;
            pr.precisionMm = p;
            for (const Study& st : res.studies)
                if (st.precisionMm == p && pr.trials.empty())
                    pr.trials.assign(st.trials.begin(),
                                     st.trials.begin() +
                                         std::min<std::size_t>(opt.sweepTrials, st.trials.size()));
            const int have = static_cast<int>(pr.trials.size());
            if (have < opt.sweepTrials) {
                auto more = runner.run(p, have, opt.sweepTrials - have, Region{}, "sweep");
                pr.trials.insert(pr.trials.end(), more.begin(), more.end());
            }
            summarisePrecision(&pr, res.specs, res.nominalValues);
            res.sweep.push_back(std::move(pr));
        }
        // The required precision: the largest swept precision that meets the yield goal
        // together with every smaller one.
        std::vector<const PrecisionResult*> order;
        for (const PrecisionResult& pr : res.sweep) order.push_back(&pr);
        std::sort(order.begin(), order.end(),
                  [](auto* a, auto* b) { return a->precisionMm < b->precisionMm; });
        for (const PrecisionResult* pr : order) {
            const double y = double(pr->passes.back()) / double(pr->trials.size());
            if (y < opt.yieldGoal) break;
            res.requiredPrecisionMm = pr->precisionMm;
        }
    }
    if (control.resume && control.resume->runs.size() > journal.runs.size())
        throw InputError(control.resumeFile, "/state/runs",
                         "expected at most the " + std::to_string(journal.runs.size()) +
                             " runs this study makes, got " +
                             std::to_string(control.resume->runs.size()));
    res.timing.totalS = seconds(tStart, Clock::now());
    return res;
}

}  // namespace

long long StudyJournal::trialRenders() const {
    long long n = 0;
    for (const Run& r : runs) n += static_cast<long long>(r.records.size());
    return n;
}

ToleranceResult runToleranceStudy(Renderer& renderer, const DesignFolder& design,
                                  const ToleranceOptions& opt, const ToleranceProgress& progress) {
    return *runToleranceStudy(renderer, design, opt, progress, StudyControl{});
}

std::optional<ToleranceResult> runToleranceStudy(Renderer& renderer, const DesignFolder& design,
                                                 const ToleranceOptions& opt,
                                                 const ToleranceProgress& progress,
                                                 const StudyControl& control) {
    try {
        return runStudy(renderer, design, opt, progress, control);
    } catch (const Stopped&) {
        return std::nullopt;
    }
}

}  // namespace caustic
