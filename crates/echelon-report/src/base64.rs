//! `data:` URIs for inlining figures in the self-contained HTML report.

use base64::engine::general_purpose::STANDARD;
use base64::Engine as _;

/// A `data:` URI holding `data` with media type `mime` (standard padded base64, RFC 4648).
pub fn data_uri(mime: &str, data: &[u8]) -> String {
    format!("data:{mime};base64,{}", STANDARD.encode(data))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn data_uri_round_trips() {
        let data: Vec<u8> = (0..=255u8).cycle().take(1000).collect();
        let uri = data_uri("image/png", &data);
        let payload = uri.strip_prefix("data:image/png;base64,").unwrap();
        assert_eq!(STANDARD.decode(payload).unwrap(), data);
        assert_eq!(
            data_uri("text/plain", b"foobar"),
            "data:text/plain;base64,Zm9vYmFy"
        );
    }
}
