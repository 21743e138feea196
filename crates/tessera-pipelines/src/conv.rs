//! Pure conversions between Tessera's depth conventions and Vulkan values (no device needed,
//! unit-tested here).

use tessera_vk::vk;

/// The compare op that also passes equal depths (for overlays drawn over their own surface).
pub fn map_or_equal(op: vk::CompareOp) -> vk::CompareOp {
    match op {
        vk::CompareOp::LESS => vk::CompareOp::LESS_OR_EQUAL,
        vk::CompareOp::GREATER => vk::CompareOp::GREATER_OR_EQUAL,
        other => other,
    }
}

/// Whether nearer fragments have greater depth (reversed-Z).
pub fn map_reversed(op: vk::CompareOp) -> bool {
    matches!(op, vk::CompareOp::GREATER | vk::CompareOp::GREATER_OR_EQUAL)
}

/// The stencil attachment format that goes with a depth format (`UNDEFINED` if it has no stencil).
pub fn map_stencil_format(depth: vk::Format) -> vk::Format {
    match depth {
        vk::Format::D32_SFLOAT_S8_UINT
        | vk::Format::D24_UNORM_S8_UINT
        | vk::Format::D16_UNORM_S8_UINT
        | vk::Format::S8_UINT => depth,
        _ => vk::Format::UNDEFINED,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn depth_conversions() {
        assert_eq!(map_or_equal(vk::CompareOp::LESS), vk::CompareOp::LESS_OR_EQUAL);
        assert_eq!(map_or_equal(vk::CompareOp::GREATER), vk::CompareOp::GREATER_OR_EQUAL);
        assert!(map_reversed(vk::CompareOp::GREATER));
        assert!(!map_reversed(vk::CompareOp::LESS));
        assert_eq!(
            map_stencil_format(vk::Format::D32_SFLOAT_S8_UINT),
            vk::Format::D32_SFLOAT_S8_UINT
        );
        assert_eq!(map_stencil_format(vk::Format::D32_SFLOAT), vk::Format::UNDEFINED);
    }
}
