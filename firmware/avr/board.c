/*
 * board.c: the ATmega328P board layer (Arduino Uno / Nano class, 16 MHz).
 *
 *   Timer1 in fast PWM mode 14 (TOP = ICR1) makes the sample grid in hardware, one period
 *   of MR_TIMER1_TICKS ticks of MR_TIMER1_PRESCALER cycles (maglev_rig.h, from the rig
 *   file's sample_time: maglevkit.firmware.period). At the start of each period its
 *   inverted compare outputs pull the SPI A/D's chip select (OC1A, D9: an MCP3201-class
 *   12-bit A/D samples on this edge) and the D/A's LDAC (OC1B, D10: an MCP4921-class 12-bit
 *   D/A's output takes its input register) low. The overflow interrupt then reads the A/D,
 *   calls fw_tick() and loads the D/A's input register (chip select D8). D5 is high while
 *   it runs (a scope, or the emulator, measures it). The output mode is the rig file's
 *   delay_samples (MR_DELAY_SAMPLES):
 *     1: the command computed one period earlier reaches the amplifier at the same cycle
 *        of every period, whatever the interrupt latency: a computation delay of exactly
 *        one sample;
 *     0: LDAC is held low, so each command reaches the amplifier as soon as it is loaded,
 *        the tick's time after the reading (as an Arduino sketch that reads, computes and
 *        writes in one go).
 *   A safety stop makes LDAC transparent and loads 0 A at once.
 *   The converters follow the rig file's bits: adc.bits = 10 (MAGLEV_ADC_INTERNAL), the
 *   on-chip A/D on A0, started by Timer1's overflow, on AVcc for a 5 V span, the internal
 *   1.1 V for 1.1 V, else on AREF (MR_ADC_VREF_MV); dac.bits = 8 (MAGLEV_DAC_PWM), 8-bit
 *   PWM on D6 (OC0A), set first thing in the interrupt (delay 1) or at once (delay 0).
 *   USART0 at 1 Mbaud (U2X, UBRR 1: exact at 16 MHz), interrupt-driven ring buffers.
 *   The hardware watchdog (15 ms) is kicked by the main loop only when the tick has run
 *   since the last kick, so a stuck interrupt or a stuck loop both reset the board, and a
 *   reset starts with the D/A at 0 A.
 * Everything else is firmware/core.
 */
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/wdt.h>
#include <util/atomic.h>

#include "fw.h"
#include "maglev_rig.h"

#if MR_TIMER1_PRESCALER == 1
#define TIMER1_CS _BV(CS10)
#elif MR_TIMER1_PRESCALER == 8
#define TIMER1_CS _BV(CS11)
#elif MR_TIMER1_PRESCALER == 64
#define TIMER1_CS (_BV(CS11) | _BV(CS10))
#elif MR_TIMER1_PRESCALER == 256
#define TIMER1_CS _BV(CS12)
#elif MR_TIMER1_PRESCALER == 1024
#define TIMER1_CS (_BV(CS12) | _BV(CS10))
#else
#error "MR_TIMER1_PRESCALER must be 1, 8, 64, 256 or 1024"
#endif
#define TIMER1_TICKS_OF(cycles) (((cycles) + MR_TIMER1_PRESCALER - 1u) / MR_TIMER1_PRESCALER)
/* CPU cycles since the period's start (16 bits, as fw_note_cycles counts them) */
#if MR_TIMER1_PRESCALER == 1
#define ELAPSED_CYCLES() TCNT1
#else
#define ELAPSED_CYCLES()                                                                   \
    (TCNT1 >= 65536UL / MR_TIMER1_PRESCALER ? 0xFFFFu                                      \
                                             : (uint16_t)(TCNT1 * MR_TIMER1_PRESCALER))
#endif

#define PIN_TIMING _BV(PD5) /* D5: high during the tick */
#define PIN_DAC_CS _BV(PB0) /* D8: SPI D/A chip select, active low */
#define PIN_ADC_CS _BV(PB1) /* D9 (OC1A): SPI A/D chip select, low at each period's start */
#define PIN_LDAC _BV(PB2)   /* D10 (OC1B, SS): the D/A's LDAC, low at each period's start */
#define PIN_MOSI _BV(PB3)
#define PIN_SCK _BV(PB5)

#define MCP4921_CONFIG 0x30u /* D/A control bits: unbuffered, gain 1x, output on */
#define ADC_CS_CYCLES 800u   /* the A/D's chip select stays low 50 us: the read's window */
#define LDAC_CYCLES 16u      /* LDAC low 1 us (the MCP4921 needs 100 ns), at least a tick */
#define COM1B_BITS (_BV(COM1B1) | _BV(COM1B0))

#define TX_SIZE 256u /* bytes; a power of two */
#define RX_SIZE 64u

#if MR_ADC_BITS == 10
#define MAGLEV_ADC_INTERNAL
#elif MR_ADC_BITS != 12
#error "the board's A/D has 12 bits (SPI) or 10 (on-chip): give the rig file adc.bits = 12 or 10"
#endif
#if MR_DAC_BITS == 8
#define MAGLEV_DAC_PWM
#elif MR_DAC_BITS != 12
#error "the board's D/A has 12 bits (SPI) or 8 (PWM): give the rig file dac.bits = 12 or 8"
#endif
#ifdef MAGLEV_ADC_INTERNAL
#if MR_ADC_VREF_MV == 5000
#define ADC_REFS _BV(REFS0) /* AVcc */
#elif MR_ADC_VREF_MV == 1100
#define ADC_REFS (_BV(REFS1) | _BV(REFS0)) /* the internal 1.1 V */
#else
#define ADC_REFS 0u /* AREF, wired to the rig's reference */
#endif
#endif

static fw_state fw;
#ifndef MAGLEV_ARDUINO
static volatile uint8_t tx_buf[TX_SIZE];
static volatile uint8_t tx_head, tx_tail;
static volatile uint8_t rx_buf[RX_SIZE];
static volatile uint8_t rx_head, rx_tail;
#endif
static volatile uint8_t ticked;
static uint8_t late_next;
static uint8_t was_running;
#ifdef MAGLEV_DAC_PWM
static uint8_t pwm_next; /* the duty the next tick sets */
#endif

static uint8_t spi(uint8_t out)
{
    SPDR = out;
    while (!(SPSR & _BV(SPIF))) {
    }
    return SPDR;
}

static uint16_t read_adc(void)
{
#ifdef MAGLEV_ADC_INTERNAL
    while (!(ADCSRA & _BV(ADIF))) { /* started by the timer at the period's start */
    }
    ADCSRA |= _BV(ADIF);
    return ADC;
#else
    const uint8_t hi = spi(0); /* the chip select went low at the period's start */
    const uint8_t lo = spi(0);
    return (uint16_t)(((uint16_t)(hi & 0x1Fu) << 7) | (lo >> 1));
#endif
}

/* Load the D/A's input register; its output follows at the next period's start (delay 1)
 * or at once (delay 0, or after a stop: LDAC low). */
static void load_dac(uint16_t code)
{
#ifdef MAGLEV_DAC_PWM
    pwm_next = (uint8_t)code;
#if MR_DELAY_SAMPLES == 0
    OCR0A = pwm_next;
#endif
#else
    PORTB &= (uint8_t)~PIN_DAC_CS;
    spi((uint8_t)(MCP4921_CONFIG | (code >> 8)));
    spi((uint8_t)code);
    PORTB |= PIN_DAC_CS;
#endif
}

/* LDAC from the timer (at each period's start), or held low: the output follows each load
 * at once. */
static void ldac_from_timer(uint8_t on)
{
    if (on) {
        PORTB |= PIN_LDAC; /* idle level while the timer drives the pin */
        TCCR1A |= COM1B_BITS;
    } else {
        TCCR1A &= (uint8_t)~COM1B_BITS;
        PORTB &= (uint8_t)~PIN_LDAC;
    }
}

ISR(TIMER1_OVF_vect)
{
#if defined(MAGLEV_DAC_PWM) && MR_DELAY_SAMPLES == 1
    OCR0A = pwm_next;
#endif
    ticked = 1;
    if (!fw.running) {
        was_running = 0;
        return; /* idle: the D/A holds the 0 A loaded at start-up or at the stop */
    }
    if (!was_running) {
        was_running = 1;
#if MR_DELAY_SAMPLES == 1
        ldac_from_timer(1);
#endif
    }
    PORTD |= PIN_TIMING;
    const uint16_t code = read_adc();
    /* The computation takes much of a period: let the UART's receive interrupt run
     * meanwhile (its buffer holds two bytes, 20 us at 1 Mbaud), but hold the transmitter's
     * until the tick ends: the telemetry can wait, the tick should not. The tick's own
     * interrupt stays masked, so it never nests. */
    const uint8_t tx_on = UCSR0B & _BV(UDRIE0);
    UCSR0B &= (uint8_t)~_BV(UDRIE0);
    TIMSK1 &= (uint8_t)~_BV(TOIE1);
    sei();
    const uint16_t dac = fw_tick(&fw, code, late_next);
    cli();
    TIMSK1 |= _BV(TOIE1);
    UCSR0B |= tx_on;
    if (!fw.running) {
        ldac_from_timer(0); /* a stop: 0 A now, not at the next period */
    }
    load_dac(dac);
    fw_note_cycles(&fw, ELAPSED_CYCLES());
    late_next = (TIFR1 & _BV(TOV1)) ? 1u : 0u; /* the next period began during this one */
    PORTD &= (uint8_t)~PIN_TIMING;
}

#ifndef MAGLEV_ARDUINO
ISR(USART_RX_vect)
{
    const uint8_t b = UDR0;
    const uint8_t next = (uint8_t)((rx_head + 1u) & (RX_SIZE - 1u));
    if (next != rx_tail) {
        rx_buf[rx_head] = b;
        rx_head = next;
    }
}

ISR(USART_UDRE_vect)
{
    if (tx_tail == tx_head) {
        UCSR0B &= (uint8_t)~_BV(UDRIE0);
        return;
    }
    UDR0 = tx_buf[tx_tail];
    tx_tail = (uint8_t)((tx_tail + 1u) & (TX_SIZE - 1u));
}

/* Queue a frame whole, or drop it whole when the buffer lacks room. */
static void send(const uint8_t *data, uint8_t n)
{
    uint8_t head = tx_head;
    const uint8_t used = (uint8_t)(head - tx_tail);
    if (n == 0u || (uint16_t)used + n >= TX_SIZE) {
        return;
    }
    for (uint8_t i = 0; i < n; i++) {
        tx_buf[head] = data[i];
        head = (uint8_t)((head + 1u) & (TX_SIZE - 1u));
    }
    tx_head = head; /* publish the whole frame at once */
    UCSR0B |= _BV(UDRIE0);
}

static int uart_read(void)
{
    if (rx_tail == rx_head) {
        return -1;
    }
    const uint8_t b = rx_buf[rx_tail];
    rx_tail = (uint8_t)((rx_tail + 1u) & (RX_SIZE - 1u));
    return b;
}
#else
#include "fw_arduino.h" /* the sketch owns main() and the UART */
#define send maglev_uart_send
#define uart_read maglev_uart_read
#endif

static void setup(void)
{
    PORTB = PIN_ADC_CS | PIN_DAC_CS; /* chip selects high before they become outputs */
    DDRB = PIN_ADC_CS | PIN_DAC_CS | PIN_LDAC | PIN_MOSI | PIN_SCK;
    DDRD = PIN_TIMING;
    SPCR = _BV(SPE) | _BV(MSTR); /* mode 0, f/4 */
    SPSR = _BV(SPI2X);           /* f/2 = 8 MHz */
#ifdef MAGLEV_ADC_INTERNAL
    ADMUX = ADC_REFS;                                         /* channel 0 (A0) */
    ADCSRB = _BV(ADTS2) | _BV(ADTS1);                          /* start on Timer1 overflow */
    ADCSRA = _BV(ADEN) | _BV(ADATE) | _BV(ADPS2) | _BV(ADPS0); /* f/32: 26 us a conversion */
#endif
#ifdef MAGLEV_DAC_PWM
    DDRD |= _BV(PD6);
    TCCR0A = _BV(COM0A1) | _BV(WGM01) | _BV(WGM00); /* fast PWM on OC0A, 62.5 kHz */
    TCCR0B = _BV(CS00);
#endif
    ldac_from_timer(0);
    load_dac(fw_dac_code(0.0f));
#ifndef MAGLEV_ARDUINO
    UCSR0A = _BV(U2X0);
    UBRR0 = 1; /* 16 MHz / (8 * (1 + 1)) = 1 Mbaud */
    UCSR0B = _BV(RXEN0) | _BV(TXEN0) | _BV(RXCIE0);
    UCSR0C = _BV(UCSZ01) | _BV(UCSZ00); /* 8N1 */
#endif
    ICR1 = MR_TIMER1_TICKS - 1u;
    OCR1A = TIMER1_TICKS_OF(ADC_CS_CYCLES) - 1u;
    OCR1B = TIMER1_TICKS_OF(LDAC_CYCLES) - 1u;
    TCCR1A = _BV(COM1A1) | _BV(COM1A0) | _BV(WGM11); /* OC1A: low from BOTTOM to OCR1A */
    TCCR1B = _BV(WGM13) | _BV(WGM12) | TIMER1_CS;    /* fast PWM, TOP = ICR1 */
    TIMSK1 = _BV(TOIE1);
}

static uint8_t frame[MP_MAX_WIRE];

/* Start-up: the reset cause, the core, the converters at 0 A, Timer1, the watchdog. */
static void start(void)
{
    const uint8_t reset = (MCUSR & _BV(WDRF)) ? FW_WATCHDOG_RESET : FW_POWER_ON;
    MCUSR = 0;
    wdt_disable();
    fw_init(&fw, reset);
    setup();
    wdt_enable(WDTO_15MS);
    sei();
}

/* One turn of the main loop: the watchdog, the host's bytes, one telemetry record. */
static void turn(void)
{
    if (ticked) {
        ticked = 0;
        wdt_reset();
    }
    for (int b = uart_read(); b >= 0; b = uart_read()) {
        mp_msg msg;
        if (mp_rx_byte(&fw.rx, (uint8_t)b, &msg)) {
            uint8_t reply;
            ATOMIC_BLOCK(ATOMIC_RESTORESTATE) { reply = fw_handle(&fw, &msg); }
            send(frame, fw_reply(&fw, reply, &msg, frame));
        }
    }
    fw_record rec; /* one record a turn, so the turn's watchdog kick comes round */
    uint8_t have;
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) { have = fw_take_record(&fw, &rec); }
    if (have) {
        send(frame, fw_record_frame(&fw, &rec, frame));
    }
}

#ifdef MAGLEV_ARDUINO
void maglev_setup(void) { start(); }
void maglev_loop(void) { turn(); }
#else
int main(void)
{
    start();
    for (;;) {
        turn();
    }
}
#endif
