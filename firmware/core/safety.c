/* safety.c: fs_check, in the order of the rules' codes (docs/realtime.md). */
#include "safety.h"

#include <math.h>
#include <string.h>

static float max2(float a, float b) { return a > b ? a : b; }
static float min2(float a, float b) { return a < b ? a : b; }

int32_t fs_order_key(float x)
{
    int32_t b;
    memcpy(&b, &x, sizeof b);
    return b < 0 ? (int32_t)(b ^ 0x7FFFFFFF) : b;
}

void fs_init(const fs_limits *lim, fs_state *s)
{
    /* The whole codes that pass the rail (code > 0, code < top), span and window rules:
     * from ceil of the largest low limit to floor of the smallest high one (exact in
     * float), within the codes a uint16_t holds. */
    const float lo =
        ceilf(max2(max2(lim->span_lo, lim->window_lo), lim->adc_clips ? 1.0f : 0.0f));
    const float hi = floorf(min2(min2(min2(lim->span_hi, lim->window_hi), 65535.0f),
                                 lim->adc_clips ? ceilf(lim->adc_top) - 1.0f : 65535.0f));
    if (hi >= lo && hi >= 0.0f) {
        s->pass_lo = lo > 0.0f ? (uint16_t)lo : 0u;
        s->pass_hi = (uint16_t)hi;
    } else {
        s->pass_lo = 1u;
        s->pass_hi = 0u;
    }
    /* Within +-min(continuous, peak) with no heat spent, the clamp leaves the command and
     * the I^2t sum stays 0, which passes a budget >= 0. */
    s->cool = fs_order_key(
        lim->budget >= 0.0f ? min2(lim->continuous_current, lim->peak_current) : -1.0f);
    s->last_code = -1;
    s->same_run = 0;
    s->support_run = 0;
    s->face_run = 0;
    s->heat = 0.0f;
    s->command = 0.0f;
}

static uint8_t trip(uint8_t reason, float *write)
{
    *write = 0.0f;
    return reason;
}

/* The rare paths apart, so the healthy sample's path keeps few registers to save. */
#ifdef __GNUC__
#define FS_COLD __attribute__((noinline, cold))
#define FS_INLINE inline __attribute__((always_inline))
#else
#define FS_COLD
#define FS_INLINE inline
#endif

/* The rail, span and window rules one by one, for a code outside [pass_lo, pass_hi]:
 * the first that trips, or FS_OK. */
static FS_COLD uint8_t code_rules(const fs_limits *lim, uint16_t code)
{
    const float c = (float)code;
    if (lim->adc_clips && (c <= 0.0f || c >= lim->adc_top)) {
        return FS_ADC_RAIL;
    }
    if (c < lim->span_lo || c > lim->span_hi) {
        return FS_OUT_OF_SPAN;
    }
    if (c < lim->window_lo || c > lim->window_hi) {
        return FS_OUT_OF_WINDOW;
    }
    return FS_OK;
}

/* A command's rules' outcome: the first rule that trips (or FS_OK), the clamped command
 * and the I^2t after the sample. */
typedef struct {
    float w, heat;
    uint8_t reason;
} fs_command;

/* The command rules one by one, for a command beyond +-cool or with heat spent. */
static FS_COLD fs_command command_rules(const fs_limits *lim, float heat_before, float command,
                                        float elapsed)
{
    fs_command out = {0.0f, 0.0f, FS_BAD_COMMAND};
    if (!isfinite(command)) {
        return out;
    }
    out.w = command < -lim->peak_current ? -lim->peak_current
            : (command > lim->peak_current ? lim->peak_current : command);
    const float ic = lim->continuous_current;
    /* Within the continuous rating with nothing spent the budget stays at 0: the sum
     * below would give 0 too (|w| <= ic gives w * w <= ic * ic), without its work. */
    const float heat_raw = heat_before == 0.0f && fabsf(out.w) <= ic
                               ? 0.0f
                               : heat_before + (out.w * out.w - ic * ic) * elapsed;
    out.heat = heat_raw > 0.0f ? heat_raw : 0.0f;
    out.reason = out.heat > lim->budget ? FS_CURRENT_BUDGET : FS_OK;
    return out;
}

/* A stop rule's up/down count after the sample code with the command of key i_key held:
 * integer comparisons with the code's band. Counting (count_lo <= key <= hi) adds one; at
 * the stop without counting (at_lo <= key < count_lo) takes one back, down to 0; away
 * from the stop the count restarts at 0. */
static FS_INLINE uint16_t stop_run(const fs_stop *stop, uint16_t run, uint16_t code,
                                   int32_t i_key)
{
    const uint16_t k = (uint16_t)(code - stop->first); /* a code below first wraps */
    if (k >= stop->count) {
        return 0u;
    }
    const fs_band *b = &stop->bands[k];
    if (i_key > FS_ROM_I32(&b->hi) || i_key < FS_ROM_I32(&b->at_lo)) {
        return 0u;
    }
    if (i_key >= FS_ROM_I32(&b->count_lo)) {
        return (uint16_t)(run + 1u);
    }
    return run > 0u ? (uint16_t)(run - 1u) : 0u;
}

/* The key of +inf: a larger key is a positive NaN's. */
#define FS_KEY_INF 0x7F800000L

uint8_t fs_check(const fs_limits *lim, const fs_stops *stops, fs_state *s, uint16_t code,
                 float command, float elapsed, float *write)
{
    /* elapsed > max_gap on the keys (max_gap > 0, so the zeros' keys order as they do;
     * a NaN elapsed is not greater) */
    const int32_t e_key = fs_order_key(elapsed);
    if (e_key > fs_order_key(lim->max_gap) && e_key <= FS_KEY_INF) {
        return trip(FS_OVERRUN, write);
    }
    if (code < s->pass_lo || code > s->pass_hi) {
        const uint8_t reason = code_rules(lim, code);
        if (reason != FS_OK) {
            return trip(reason, write);
        }
    }
    const uint16_t same_run = (int32_t)code == s->last_code ? (uint16_t)(s->same_run + 1u) : 1u;
    if (lim->frozen_samples > 0u && same_run > lim->frozen_samples) {
        return trip(FS_FROZEN, write);
    }
    const int32_t i_key = fs_order_key(s->command);
    const uint16_t support_run = stop_run(&stops->support, s->support_run, code, i_key);
    if (support_run > lim->stop_samples) {
        return trip(FS_AT_SUPPORT, write);
    }
    const uint16_t face_run = stop_run(&stops->face, s->face_run, code, i_key);
    if (face_run > lim->stop_samples) {
        return trip(FS_AT_FACE, write);
    }
    float w = command, heat = 0.0f;
    /* heat is +0 or positive: zero bits; |command|'s key within cool's (NaN's is not) */
    if (!(fs_order_key(s->heat) == 0 && fs_order_key(fabsf(command)) <= s->cool)) {
        const fs_command c = command_rules(lim, s->heat, command, elapsed);
        if (c.reason != FS_OK) {
            return trip(c.reason, write);
        }
        w = c.w;
        heat = c.heat;
    }
    s->last_code = (int32_t)code;
    s->same_run = same_run;
    s->support_run = support_run;
    s->face_run = face_run;
    s->heat = heat;
    s->command = w;
    *write = w;
    return FS_OK;
}
