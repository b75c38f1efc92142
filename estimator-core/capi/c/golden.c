/* C test program for the estimator-core C interface: loads the golden blob, pushes the golden
 * frames with both activations (the paper's airframe, ws_estimator_init), then with another
 * airframe and the network on every second frame (ws_estimator_init_airframe, tag A: the
 * constants of the host's golden::other_airframe), and prints every estimate in the Rust
 * firmware's text format
 * ("G <act F|L> <frame> <status hex> <source> " then wind, physics, sigma as f32 bit patterns),
 * so CI can diff host-gcc, M4F-under-QEMU and Rust-firmware outputs bit for bit.
 * Uses only windswarm_estimator.h; platform.h gives text output and exit (host or M4F). */
#include "windswarm_estimator.h"
#include "platform.h"

/* The golden vectors, embedded at build time (GOLDEN_BLOB / GOLDEN_FRAMES are file paths). */
#define STR2(x) #x
#define STR(x) STR2(x)
__asm__(".section .rodata\n"
        ".balign 8\n"
        ".global golden_blob\n"
        "golden_blob:\n"
        ".incbin \"" STR(GOLDEN_BLOB) "\"\n"
        ".global golden_blob_end\n"
        "golden_blob_end:\n"
        ".balign 4\n"
        ".global golden_frames\n"
        "golden_frames:\n"
        ".incbin \"" STR(GOLDEN_FRAMES) "\"\n"
        ".global golden_frames_end\n"
        "golden_frames_end:\n"
        ".text\n");
extern const uint8_t golden_blob[], golden_blob_end[];
extern const uint8_t golden_frames[], golden_frames_end[];

/* 11 features then the yaw, little-endian f32. */
#define FRAME_VALUES 12

/* Caller-provided storage: the header's bound, aligned as it asks. */
static union {
    uint64_t align;
    uint8_t bytes[WS_ESTIMATOR_STORAGE_SIZE];
} storage;

static uint32_t le32(const uint8_t *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

static float f32_from_bits(uint32_t u)
{
    union { uint32_t u; float f; } v;
    v.u = u;
    return v.f;
}

static uint32_t bits(float f)
{
    union { float f; uint32_t u; } v;
    v.f = f;
    return v.u;
}

/* Appends `digits` hex digits of x. */
static char *hex(char *p, uint32_t x, int digits)
{
    static const char d[] = "0123456789abcdef";
    for (int i = digits - 1; i >= 0; i--)
        *p++ = d[(x >> (4 * i)) & 0xf];
    return p;
}

static char *dec(char *p, uint32_t x)
{
    char t[10];
    int n = 0;
    do {
        t[n++] = (char)('0' + x % 10);
        x /= 10;
    } while (x);
    while (n)
        *p++ = t[--n];
    return p;
}

static void fail(const char *what, int32_t code)
{
    char line[64], *p = line;
    for (const char *s = "FAIL "; *s; s++)
        *p++ = *s;
    for (; *what; what++)
        *p++ = *what;
    *p++ = ' ';
    *p++ = '-';
    p = dec(p, (uint32_t)-code);
    *p++ = '\n';
    *p = 0;
    platform_print(line);
    platform_exit(1);
}

int main(void)
{
    const size_t blob_len = (size_t)(golden_blob_end - golden_blob);
    const size_t n_frames = (size_t)(golden_frames_end - golden_frames) / (4 * FRAME_VALUES);
    const uint32_t activations[3] = {WS_ACTIVATION_FAST, WS_ACTIVATION_LIBM, WS_ACTIVATION_FAST};
    const char tags[3] = {'F', 'L', 'A'};
    WsAirframe other;

    if (ws_estimator_size() > sizeof storage.bytes || ws_estimator_align() > WS_ESTIMATOR_STORAGE_ALIGN)
        fail("storage bound below ws_estimator_size/align", WS_ERR_STORAGE_SIZE);
    if (ws_airframe_paper(&other) != WS_OK)
        fail("ws_airframe_paper", WS_ERR_NULL);
    other.mass = 3.2;
    other.k_thrust = 1.3e-5;
    other.motor_tau = 0.06;
    other.omega_max = 1100.0;
    other.air_density = 1.15;
    other.cd_xy = 0.09;
    other.cd_z = 0.13;
    for (int a = 0; a < 3; a++) {
        WsEstimator *est = 0;
        int32_t rc = a < 2 ? ws_estimator_init(&storage, sizeof storage.bytes, golden_blob,
                                               blob_len, activations[a], &est)
                           : ws_estimator_init_airframe(&storage, sizeof storage.bytes,
                                                        golden_blob, blob_len, activations[a],
                                                        &other, 2, &est);
        if (rc != WS_OK)
            fail("ws_estimator_init", rc);
        for (size_t k = 0; k < n_frames; k++) {
            const uint8_t *b = golden_frames + k * 4 * FRAME_VALUES;
            float v[FRAME_VALUES];
            for (int i = 0; i < FRAME_VALUES; i++)
                v[i] = f32_from_bits(le32(b + 4 * i));
            WsFrame f = {v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8], v[9], v[10]};
            WsEstimate e;
            rc = ws_estimator_push(est, &f, v[11], &e);
            if (rc != WS_OK)
                fail("ws_estimator_push", rc);
            const float out[9] = {e.wind.n, e.wind.e, e.wind.d,
                                  e.physics.n, e.physics.e, e.physics.d,
                                  e.physics_sigma.n, e.physics_sigma.e, e.physics_sigma.d};
            char line[160], *p = line;
            *p++ = 'G';
            *p++ = ' ';
            *p++ = tags[a];
            *p++ = ' ';
            p = dec(p, (uint32_t)k);
            *p++ = ' ';
            p = hex(p, e.status, e.status > 0xff ? 3 : 2); /* as Rust's {:02x} */
            *p++ = ' ';
            p = dec(p, e.source);
            for (int i = 0; i < 9; i++) {
                *p++ = ' ';
                p = hex(p, bits(out[i]), 8);
            }
            *p++ = '\n';
            *p = 0;
            platform_print(line);
        }
        if (ws_estimator_release(est) != WS_OK)
            fail("ws_estimator_release", WS_ERR_NOT_INITIALISED);
        if (ws_estimator_push(est, 0, 0.0f, 0) != WS_ERR_NULL)
            fail("push with NULL frame accepted", WS_ERR_NULL);
    }
    {
        /* A value the drag inversion cannot use is refused, and so is network_every 0. */
        WsEstimator *est = 0;
        WsAirframe bad = other;
        bad.cd_z = -1.0;
        if (ws_estimator_init_airframe(&storage, sizeof storage.bytes, golden_blob, blob_len,
                                       WS_ACTIVATION_FAST, &bad, 1, &est) != WS_ERR_PARAMS)
            fail("negative cd_z accepted", WS_ERR_PARAMS);
        if (ws_estimator_init_airframe(&storage, sizeof storage.bytes, golden_blob, blob_len,
                                       WS_ACTIVATION_FAST, &other, 0, &est) != WS_ERR_PARAMS)
            fail("network_every 0 accepted", WS_ERR_PARAMS);
    }
    platform_print("DONE\n");
    return 0;
}
