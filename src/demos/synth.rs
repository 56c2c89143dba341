//! Synthetic reference walks (placeholder).
