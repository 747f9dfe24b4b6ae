/*
 * mac_check.c: the AVR assembly of a fixed-point export's multiply-accumulate against its
 * definition (tests/firmware/test_mac_avr.py). For pseudo-random accumulators and inputs
 * (xorshift32 from a fixed seed) it sends over the UART, little-endian, per case: acc, x,
 * then MC_MAC_ADD and MC_MAC_SUB of x with each constant below (the assembly leaves out a
 * zero byte's products, so the constants have zero bytes in each place).
 */
#include <avr/io.h>

#include "maglev_controller.h"

#define CASES 64u

static uint32_t state = 2463534242u;

static uint32_t next(void)
{
    state ^= state << 13;
    state ^= state >> 17;
    state ^= state << 5;
    return state;
}

static void send(uint32_t v)
{
    for (uint8_t i = 0; i < 4u; i++) {
        while (!(UCSR0A & _BV(UDRE0))) {
        }
        UDR0 = (uint8_t)(v >> (8u * i));
    }
}

#define CHECK(k)                 \
    do {                         \
        uint32_t add = acc;      \
        uint32_t sub = acc;      \
        MC_MAC_ADD(add, x, (k)); \
        MC_MAC_SUB(sub, x, (k)); \
        send(add);               \
        send(sub);               \
    } while (0)

int main(void)
{
    UCSR0A = _BV(U2X0);
    UBRR0 = 1; /* 1 Mbaud at 16 MHz */
    UCSR0B = _BV(TXEN0);
    UCSR0C = _BV(UCSZ01) | _BV(UCSZ00);
    for (uint8_t n = 0; n < CASES; n++) {
        const uint32_t acc = next();
        const int32_t x = (int32_t)next();
        send(acc);
        send((uint32_t)x);
        CHECK(43371UL);       /* two zero high bytes */
        CHECK(42467328UL);    /* two zero low bytes */
        CHECK(305397931UL);   /* a zero byte between nonzero ones */
        CHECK(2242831922UL);  /* the top bit set */
        CHECK(4294967295UL);  /* every bit */
    }
    for (;;) {
    }
}
