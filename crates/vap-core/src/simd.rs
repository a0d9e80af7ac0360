//! The one place the core chooses a SIMD width: [`avx2_dispatch!`] declares a function that
//! runs a loop compiled for AVX2 where the CPU has it (x86-64), and as compiled otherwise (SSE2
//! on x86-64, SIMD128 or scalar on wasm32).
//!
//! The hottest loops (`*_lanes` functions, `#[inline(always)]`) are written once over fixed-size
//! lane arrays; the AVX2 copy is the same code inlined into a function compiled with AVX2
//! enabled (three-operand VEX forms, fewer register moves). Every value is computed with the
//! same operations in the same order either way, so the results are the same to the bit: each
//! loop's test runs the dispatching function (the AVX2 copy, on a CPU that has it) against the
//! lanes function and compares the bits (docs/numerics.md, "SIMD fast paths").

/// Whether the CPU has AVX2 (x86-64 only; std caches the answer).
#[cfg(target_arch = "x86_64")]
pub(crate) fn avx2() -> bool {
    std::is_x86_feature_detected!("avx2")
}

/// `avx2_dispatch! { fn name(a: A, b: B) -> R = lanes_fn }` declares `name`, which calls
/// `lanes_fn(a, b)` — compiled for AVX2 where the CPU has it, else as compiled. Arguments are
/// plain names; `lanes_fn` is a path (`Type::method` takes the receiver as first argument,
/// `lanes::<4>` or `lanes::<K>` its const generic, and `name` may declare one:
/// `fn name<const K: usize>(…) = lanes::<K>`). `lanes_fn` must be `#[inline(always)]`: inlined into the AVX2 copy, its
/// body is compiled with AVX2.
macro_rules! avx2_dispatch {
    (
        $(#[$meta:meta])*
        $vis:vis fn $name:ident $(<const $c:ident: $ct:ty>)?
        ($($arg:ident: $ty:ty),* $(,)?) $(-> $ret:ty)? = $lanes:path
    ) => {
        $(#[$meta])*
        $vis fn $name $(<const $c: $ct>)? ($($arg: $ty),*) $(-> $ret)? {
            /// The lanes function compiled for AVX2.
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx2")]
            #[allow(clippy::too_many_arguments)]
            fn avx2_copy $(<const $c: $ct>)? ($($arg: $ty),*) $(-> $ret)? {
                $lanes($($arg),*)
            }
            #[cfg(target_arch = "x86_64")]
            if $crate::simd::avx2() {
                #[allow(unsafe_code)]
                // SAFETY: `avx2_copy` needs only AVX2, which the CPU was just found to have;
                // its body is the safe lanes function.
                return unsafe { avx2_copy $(::<$c>)? ($($arg),*) };
            }
            $lanes($($arg),*)
        }
    };
}

pub(crate) use avx2_dispatch;
