//! Cortex-M4F replay firmware for `sim-host replay --via qemu` (mps2-an386 under
//! qemu-system-arm): the framed stream of `estimator_core::link` over the CMSDK APB UART0, the
//! weight blob first, then one estimate per frame, for as long as the host sends.
//!
//! The blob arrives in [`BlobChunk`]s into RAM standing in for flash, is checked with
//! `Blob::new_checked` here on the device and bound as aligned `&[f32]`, as the golden program
//! binds its flash copy. Without a blob the drag inversion answers alone, as on the host. A
//! corrupted frame is reported on semihosting stderr and skipped. Semihosting is used for that
//! and nothing else: the UART carries only frames.
#![no_std]
#![no_main]

use core::ptr::addr_of_mut;
// Links cortex-m's single-core critical-section implementation (semihosting output uses it).
use cortex_m as _;
use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, heprintln};
use estimator_core::link::{
    self, BlobAssembler, BlobChunk, BlobRefusal, Decoder, EstimateMsg, FromDevice, MAX_FRAME,
    ToDevice,
};
use estimator_core::{Blob, DefaultEstimator, EstimatorParams};

/// The CMSDK APB UART0 of the mps2 boards (`-serial` 0 in QEMU): one byte each way, polled.
mod uart {
    const BASE: usize = 0x4000_4000;
    const DATA: usize = BASE;
    const STATE: usize = BASE + 0x04;
    const CTRL: usize = BASE + 0x08;
    const BAUDDIV: usize = BASE + 0x10;
    const TX_FULL: u32 = 1 << 0;
    const RX_FULL: u32 = 1 << 1;
    const INTCLEAR: usize = BASE + 0x0C;
    const TX_EN: u32 = 1 << 0;
    const RX_EN: u32 = 1 << 1;
    const RX_IRQ_EN: u32 = 1 << 3;
    /// UART0's receive interrupt on the mps2-an386 NVIC.
    const RX_IRQ: u32 = 1 << 0;
    const NVIC_ISER0: usize = 0xE000_E100;
    const NVIC_ICPR0: usize = 0xE000_E280;

    fn read_reg(addr: usize) -> u32 {
        // SAFETY: a UART0 register of the mps2 memory map, read as a 32-bit word.
        unsafe { core::ptr::read_volatile(addr as *const u32) }
    }

    fn write_reg(addr: usize, v: u32) {
        // SAFETY: a UART0 register of the mps2 memory map, written as a 32-bit word.
        unsafe { core::ptr::write_volatile(addr as *mut u32, v) }
    }

    /// Enables both directions and the receive interrupt, which only wakes the core from
    /// `wfi` (interrupts stay masked: no handler runs). The divider's minimum (16) is the
    /// fastest the UART allows; QEMU does not pace bytes by it.
    pub fn init() {
        cortex_m::interrupt::disable();
        write_reg(BAUDDIV, 16);
        write_reg(CTRL, TX_EN | RX_EN | RX_IRQ_EN);
        write_reg(NVIC_ISER0, RX_IRQ);
    }

    /// The next received byte. Waits asleep, so the emulator's CPU thread leaves the host
    /// core to the thread that feeds the UART (a busy poll halves the byte rate on a loaded
    /// host).
    pub fn read() -> u8 {
        while read_reg(STATE) & RX_FULL == 0 {
            cortex_m::asm::wfi();
        }
        let b = (read_reg(DATA) & 0xff) as u8;
        // Interrupt line first, then the NVIC's latch: a byte arriving in between leaves
        // RX_FULL set, which the loop above sees before sleeping.
        write_reg(INTCLEAR, RX_FULL);
        write_reg(NVIC_ICPR0, RX_IRQ);
        b
    }

    /// Sends `bytes`, each once the transmit register is free.
    pub fn write(bytes: &[u8]) {
        for &b in bytes {
            while read_reg(STATE) & TX_FULL != 0 {}
            write_reg(DATA, u32::from(b));
        }
    }
}

/// Largest blob taken: the M4F weight budget.
const BLOB_CAPACITY: usize = 256 * 1024;

#[repr(C, align(4))]
struct Aligned<const N: usize>([u8; N]);

/// Where the received blob lives (the flash a real board would write), 4-byte aligned so the
/// weights bind as `&[f32]`.
static mut BLOB_STORAGE: Aligned<BLOB_CAPACITY> = Aligned([0; BLOB_CAPACITY]);

/// The estimator, as in the golden program: a static initialised at compile time.
static mut ESTIMATOR: DefaultEstimator<'static> =
    DefaultEstimator::physics_only(&EstimatorParams::DEFAULT);

fn send(msg: &FromDevice) {
    let mut wire = [0u8; MAX_FRAME];
    // Every FromDevice fits MAX_FRAME (tested in estimator-core).
    let n = link::encode(msg, &mut wire).unwrap_or(0);
    uart::write(wire.get(..n).unwrap_or(&[]));
}

/// Binds a complete blob, checked here, to the estimator.
fn bind(bytes: &'static [u8], estimator: &mut DefaultEstimator<'static>) -> FromDevice {
    let refused = FromDevice::BlobRefused;
    let Ok(blob) = Blob::new_checked(bytes) else {
        return refused(BlobRefusal::Invalid);
    };
    let Ok(model) = blob.model_aligned() else {
        return refused(BlobRefusal::Invalid);
    };
    // The airframe and log rate the blob was trained for: a device holds no flight config,
    // so the host refuses a replay via qemu whose --config names another vehicle.
    let params = EstimatorParams::for_physics(blob.meta().trained_for.physics());
    if estimator.set_model(model, &params).is_err() {
        return refused(BlobRefusal::DoesNotFit);
    }
    FromDevice::BlobLoaded {
        len: bytes.len() as u32,
        id: blob.id(),
    }
}

/// Takes one blob chunk; the answer to send, if any (a refusal, or the outcome of the last
/// chunk). The assembler is consumed by a complete blob: one blob per run, never rewritten
/// while the estimator borrows it.
fn take_chunk(
    assembler: &mut Option<BlobAssembler<'static>>,
    chunk: &BlobChunk<'_>,
    estimator: &mut DefaultEstimator<'static>,
) -> Option<FromDevice> {
    let Some(a) = assembler.as_mut() else {
        return Some(FromDevice::BlobRefused(BlobRefusal::AlreadyReceived));
    };
    match a.push(chunk) {
        Err(r) => {
            a.restart();
            Some(FromDevice::BlobRefused(r))
        }
        Ok(false) => Some(FromDevice::BlobChunkTaken {
            received: a.received() as u32,
        }),
        Ok(true) => {
            let bytes = assembler.take()?.into_blob()?;
            Some(bind(bytes, estimator))
        }
    }
}

#[entry]
fn main() -> ! {
    uart::init();
    // SAFETY: the only borrows of the two statics, taken once; main never returns.
    let (storage, estimator) = unsafe {
        (
            &mut (*addr_of_mut!(BLOB_STORAGE)).0,
            &mut *addr_of_mut!(ESTIMATOR),
        )
    };
    let mut assembler = Some(BlobAssembler::new(storage));
    let mut rx_storage = [0u8; MAX_FRAME];
    let mut rx = Decoder::new(&mut rx_storage);
    loop {
        let Some(msg) = rx.push(uart::read()) else {
            continue;
        };
        let answer = match msg.and_then(link::decode::<ToDevice>) {
            Err(e) => {
                heprintln!("windswarm-replay: dropped a frame: {}", e);
                None
            }
            Ok(ToDevice::Frame(f)) => {
                if f.reset {
                    estimator.reset();
                }
                let e = estimator.push(&f.frame, f.yaw);
                Some(FromDevice::Estimate(EstimateMsg::new(f.seq, &e)))
            }
            Ok(ToDevice::Blob(chunk)) => take_chunk(&mut assembler, &chunk, estimator),
        };
        if let Some(a) = answer {
            send(&a);
        }
    }
}

#[panic_handler]
fn panic(_info: &core::panic::PanicInfo<'_>) -> ! {
    heprintln!("windswarm-replay: panic");
    debug::exit(debug::EXIT_FAILURE);
    loop {
        cortex_m::asm::wfi();
    }
}
