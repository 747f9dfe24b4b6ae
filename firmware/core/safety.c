/* safety.c: fs_check, in the order of the rules' codes (docs/realtime.md). */
#include "safety.h"

#include <math.h>
#include <string.h>

static float max2(float a, float b) { return a > b ? a : b; }
static float min2(float a, float b) { return a < b ? a : b; }

/* How far from a stop's 0 A code its window can reach with any command the clamp lets
 * through, widened by a part in 10^4 and one code so the float rounding of this sum never
 * calls calm a code the exact rule would call at the stop. */
static float reach(float slope, float width, float peak)
{
    return (fabsf(slope) * peak + width) * 1.0001f + 1.0f;
}

/* The longest closed interval of [lo, hi] that stays a code beyond both stops' reach
 * (at[j] their 0 A codes, r[j] their reach), into *calm_lo, *calm_hi (lo > hi: none). */
static void calm_interval(float lo, float hi, const float at[2], const float r[2],
                          float *calm_lo, float *calm_hi)
{
    const uint8_t first = at[0] <= at[1] ? 0u : 1u;
    const float edges[6] = {lo, at[first] - r[first] - 1.0f,
                            at[first] + r[first] + 1.0f, at[1u - first] - r[1u - first] - 1.0f,
                            at[1u - first] + r[1u - first] + 1.0f, hi};
    *calm_lo = 1.0f;
    *calm_hi = 0.0f;
    for (uint8_t k = 0; k < 6u; k += 2u) {
        const float a = max2(edges[k], lo), b = min2(edges[k + 1u], hi);
        if (b >= a && (*calm_hi < *calm_lo || b - a > *calm_hi - *calm_lo)) {
            *calm_lo = a;
            *calm_hi = b;
        }
    }
}

int32_t fs_order_key(float x)
{
    int32_t b;
    memcpy(&b, &x, sizeof b);
    return b < 0 ? (int32_t)(b ^ 0x7FFFFFFF) : b;
}

void fs_init(const fs_limits *lim, fs_state *s)
{
    /* The codes that pass the rail, span and window rules, conservative by up to one code
     * at the rails (code 1 for > 0, top - 1 for < top). */
    const float pass_lo =
        max2(max2(lim->span_lo, lim->window_lo), lim->adc_clips ? 1.0f : -INFINITY);
    const float pass_hi =
        min2(min2(lim->span_hi, lim->window_hi), lim->adc_clips ? lim->adc_top - 1.0f : INFINITY);
    const float at[2] = {lim->support_code, lim->face_code};
    const float r[2] = {reach(lim->support_slope, lim->support_width, lim->peak_current),
                        reach(lim->face_slope, lim->face_width, lim->peak_current)};
    float calm_lo, calm_hi;
    calm_interval(pass_lo, pass_hi, at, r, &calm_lo, &calm_hi);
    s->calm_lo = fs_order_key(calm_lo);
    s->calm_hi = fs_order_key(calm_hi);
    /* Within +-min(continuous, peak) with no heat spent, the clamp leaves the command and
     * the I^2t sum stays 0, which passes a budget >= 0. */
    s->cool = fs_order_key(
        lim->budget >= 0.0f ? min2(lim->continuous_current, lim->peak_current) : -1.0f);
    s->last_code = NAN;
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

/* The cheap test first: the current. */
static uint8_t at_stop(float code, float i, float at_0a, float slope, float width, float hold)
{
    return i > hold && fabsf(code - (at_0a + slope * i)) <= width;
}

uint8_t fs_check(const fs_limits *lim, fs_state *s, float code, float command, float elapsed,
                 float *write)
{
    if (elapsed > lim->max_gap) {
        return trip(FS_OVERRUN, write);
    }
    const int32_t key = fs_order_key(code);
    const uint8_t calm = key >= s->calm_lo && key <= s->calm_hi;
    if (!calm) { /* the rules one by one */
        if (!isfinite(code)) {
            return trip(FS_BAD_READING, write);
        }
        if (lim->adc_clips && (code <= 0.0f || code >= lim->adc_top)) {
            return trip(FS_ADC_RAIL, write);
        }
        if (code < lim->span_lo || code > lim->span_hi) {
            return trip(FS_OUT_OF_SPAN, write);
        }
        if (code < lim->window_lo || code > lim->window_hi) {
            return trip(FS_OUT_OF_WINDOW, write);
        }
    }
    const uint16_t same_run = code == s->last_code ? (uint16_t)(s->same_run + 1u) : 1u;
    if (lim->frozen_samples > 0u && same_run > lim->frozen_samples) {
        return trip(FS_FROZEN, write);
    }
    const float i = s->command;
    const uint16_t support_run =
        !calm && at_stop(code, i, lim->support_code, lim->support_slope, lim->support_width,
                         lim->support_current)
            ? (uint16_t)(s->support_run + 1u)
            : 0u;
    if (support_run > lim->stop_samples) {
        return trip(FS_AT_SUPPORT, write);
    }
    const uint16_t face_run =
        !calm && at_stop(code, i, lim->face_code, lim->face_slope, lim->face_width,
                         lim->face_current)
            ? (uint16_t)(s->face_run + 1u)
            : 0u;
    if (face_run > lim->stop_samples) {
        return trip(FS_AT_FACE, write);
    }
    float w = command, heat = 0.0f;
    /* heat is +0 or positive: zero bits; |command|'s key within cool's (NaN's is not) */
    if (!(fs_order_key(s->heat) == 0 && fs_order_key(fabsf(command)) <= s->cool)) {
        /* the command rules one by one */
        if (!isfinite(command)) {
            return trip(FS_BAD_COMMAND, write);
        }
        w = command < -lim->peak_current ? -lim->peak_current
            : (command > lim->peak_current ? lim->peak_current : command);
        const float ic = lim->continuous_current;
        /* Within the continuous rating with nothing spent the budget stays at 0: the sum
         * below would give 0 too (|w| <= ic gives w * w <= ic * ic), without its work. */
        const float heat_raw = s->heat == 0.0f && fabsf(w) <= ic
                                   ? 0.0f
                                   : s->heat + (w * w - ic * ic) * elapsed;
        heat = heat_raw > 0.0f ? heat_raw : 0.0f;
        if (heat > lim->budget) {
            return trip(FS_CURRENT_BUDGET, write);
        }
    }
    s->last_code = code;
    s->same_run = same_run;
    s->support_run = support_run;
    s->face_run = face_run;
    s->heat = heat;
    s->command = w;
    *write = w;
    return FS_OK;
}
