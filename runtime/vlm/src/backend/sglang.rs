//! SGLang's native `/generate` with `return_hidden_states` (the server must run with
//! `--enable-return-hidden-states`). The final-layer hidden states at the three decision tokens
//! become d_s.
//!
//! The response's `meta_info.hidden_states` is a list of blocks: the prefill block holds one row
//! per prompt token, each decode step one row. Concatenated, the rows are the states at the
//! positions of `prompt + output[..n-1]`: the state *at* output token j (the one computed with
//! token j as input) is row `R - (n - 1) + j` of `R` rows, and the last output token has none.
//! The answer ends with `<plan>` followed by the end-of-sequence token, so all three decision
//! tokens have states. Token texts come from `meta_info.output_token_logprobs`
//! (`[logprob, token_id, text]` per output token, asked for with `return_text_in_logprobs`).
//! Multi-row (prefill) blocks are counted and dropped while parsing, keeping only their last row,
//! so that the prompt's states — megabytes per image — never sit in memory.

use super::http::{HttpClient, HttpConfig};
use super::{DecisionStates, HiddenOutcome, Vlm, VlmError, VlmReply};
use crate::request::VlmRequest;
use crate::vocab::PLAN_TOKEN;
use serde::de::{self, Deserializer, IgnoredAny, SeqAccess, Visitor};
use serde::Deserialize;
use serde_json::{json, Value};
use std::fmt;

/// How the raw `/generate` text is laid out: SGLang's native endpoint takes the prompt with the
/// model's chat template already applied, with one image placeholder per entry of `image_data`.
#[derive(Debug, Clone, PartialEq)]
pub struct ChatTemplate {
    /// Before the user turn (system turn, if any, and the user-turn opening).
    pub user_start: String,
    /// Stands for one image; the server expands it to the image's tokens.
    pub image_placeholder: String,
    /// Closes the user turn and opens the assistant turn.
    pub assistant_start: String,
}

impl ChatTemplate {
    /// Qwen2-VL / Qwen2.5-VL / Qwen3-VL (the paper's Qwen3-VL-8B).
    pub fn qwen_vl() -> Self {
        ChatTemplate {
            user_start: "<|im_start|>user\n".to_string(),
            image_placeholder: "<|vision_start|><|image_pad|><|vision_end|>".to_string(),
            assistant_start: "<|im_end|>\n<|im_start|>assistant\n".to_string(),
        }
    }

    /// The prompt text for `request`: each caption and its image placeholder, then the prompt.
    pub fn render(&self, request: &VlmRequest) -> String {
        let mut s = self.user_start.clone();
        for frame in &request.frames {
            s.push_str(&frame.caption());
            s.push('\n');
            s.push_str(&self.image_placeholder);
            s.push('\n');
        }
        s.push_str(&request.prompt);
        s.push_str(&self.assistant_start);
        s
    }
}

pub struct SglangGenerate {
    client: HttpClient,
    template: ChatTemplate,
}

impl SglangGenerate {
    pub fn new(config: HttpConfig, template: ChatTemplate) -> Result<Self, VlmError> {
        Ok(SglangGenerate {
            client: HttpClient::new(config)?,
            template,
        })
    }

    pub fn url(&self) -> String {
        self.client.config().url("generate")
    }

    /// The JSON request body for `request`.
    pub fn request_body(&self, request: &VlmRequest) -> Value {
        let config = self.client.config();
        let mut body = json!({
            "text": self.template.render(request),
            "sampling_params": {
                "max_new_tokens": config.max_tokens,
                "temperature": config.temperature,
            },
            "return_hidden_states": true,
            "return_logprob": true,
            "logprob_start_len": -1,
            "return_text_in_logprobs": true,
        });
        if !request.frames.is_empty() {
            let images: Vec<String> = request.frames.iter().map(|f| f.image.data_url()).collect();
            body["image_data"] = json!(images);
        }
        body
    }
}

impl Vlm for SglangGenerate {
    fn describe(&self) -> String {
        format!("sglang {}", self.url())
    }

    fn generate(&self, request: &VlmRequest) -> Result<VlmReply, VlmError> {
        let url = self.url();
        let response: GenerateResponse =
            self.client
                .post_json(&url, &self.request_body(request), status_hint)?;
        let protocol = |detail: String| VlmError::Protocol {
            endpoint: url.clone(),
            detail,
        };
        let hidden = response.meta_info.hidden_states.ok_or_else(|| {
            protocol(
                "no `meta_info.hidden_states`: start the server with \
                 --enable-return-hidden-states"
                    .to_string(),
            )
        })?;
        let logprobs = response.meta_info.output_token_logprobs.ok_or_else(|| {
            protocol("no `meta_info.output_token_logprobs` (return_logprob was asked)".to_string())
        })?;
        let mut pieces = Vec::with_capacity(logprobs.len());
        for (j, TokenLogprob(_, id, text)) in logprobs.into_iter().enumerate() {
            pieces.push(text.ok_or_else(|| {
                protocol(format!(
                    "output token {j} (id {id}) has no text; the server must run with its \
                     tokenizer (not --skip-tokenizer-init)"
                ))
            })?);
        }
        if let Some(n) = response.meta_info.completion_tokens {
            if n != pieces.len() {
                return Err(protocol(format!(
                    "completion_tokens is {n} but output_token_logprobs has {} entries",
                    pieces.len()
                )));
            }
        }
        let outcome = match decision_states(&pieces, &hidden) {
            Ok(states) => HiddenOutcome::Found(states),
            Err(why) => HiddenOutcome::Unaligned(why),
        };
        Ok(VlmReply {
            text: response.text,
            hidden: outcome,
        })
    }
}

fn status_hint(status: u16, body: &str) -> String {
    if status == 400 && body.contains("hidden") {
        "; start the server with --enable-return-hidden-states".to_string()
    } else if status == 404 {
        "; check the endpoint (SGLang serves /generate)".to_string()
    } else {
        String::new()
    }
}

#[derive(Deserialize)]
struct GenerateResponse {
    text: String,
    meta_info: MetaInfo,
}

#[derive(Deserialize)]
struct MetaInfo {
    #[serde(default)]
    output_token_logprobs: Option<Vec<TokenLogprob>>,
    #[serde(default)]
    hidden_states: Option<HiddenBlocks>,
    #[serde(default)]
    completion_tokens: Option<usize>,
}

/// `[logprob, token_id, text]`; the logprob is not needed.
#[derive(Deserialize)]
struct TokenLogprob(IgnoredAny, u64, Option<String>);

/// A located decision token: its text and the index of the output token it ends in.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TokenSpan {
    pub token: String,
    /// The output token holding the decision token's last character; its state is taken.
    pub last_piece: usize,
}

/// Find `<lon:…> <lat:…> <plan>` (the last such line) in the generated token texts.
pub fn locate_decision_tokens(pieces: &[String]) -> Result<[TokenSpan; 3], String> {
    let joined: String = pieces.concat();
    let mut ends = Vec::with_capacity(pieces.len());
    let mut at = 0;
    for p in pieces {
        at += p.len();
        ends.push(at);
    }
    let piece_of = |byte: usize| ends.iter().position(|&e| e > byte).unwrap_or(pieces.len());

    let plan_start = joined
        .rfind(PLAN_TOKEN)
        .ok_or_else(|| format!("no `{PLAN_TOKEN}` among the generated tokens"))?;
    let before_plan = &joined[..plan_start];
    let lat_start = before_plan
        .rfind("<lat:")
        .ok_or_else(|| format!("no `<lat:…>` token before `{PLAN_TOKEN}`"))?;
    let lat_end = before_plan[lat_start..]
        .find('>')
        .map(|e| lat_start + e)
        .ok_or_else(|| "the `<lat:` token is not closed by `>`".to_string())?;
    let lon_start = joined[..lat_start]
        .rfind("<lon:")
        .ok_or_else(|| "no `<lon:…>` token before the lateral token".to_string())?;
    let lon_end = joined[lon_start..lat_start]
        .find('>')
        .map(|e| lon_start + e)
        .ok_or_else(|| "the `<lon:` token is not closed by `>`".to_string())?;
    for gap in [
        &joined[lon_end + 1..lat_start],
        &joined[lat_end + 1..plan_start],
    ] {
        if !gap.trim().is_empty() {
            return Err(format!(
                "the decision tokens are not adjacent (found `{}` between them)",
                gap.trim()
            ));
        }
    }
    let plan_end = plan_start + PLAN_TOKEN.len() - 1;
    Ok([
        TokenSpan {
            token: joined[lon_start..=lon_end].to_string(),
            last_piece: piece_of(lon_end),
        },
        TokenSpan {
            token: joined[lat_start..=lat_end].to_string(),
            last_piece: piece_of(lat_end),
        },
        TokenSpan {
            token: PLAN_TOKEN.to_string(),
            last_piece: piece_of(plan_end),
        },
    ])
}

/// The final-layer states at the three decision tokens.
fn decision_states(pieces: &[String], hidden: &HiddenBlocks) -> Result<DecisionStates, String> {
    let spans = locate_decision_tokens(pieces)?;
    let n = pieces.len();
    let rows = hidden.row_count();
    if rows + 1 < n {
        return Err(format!(
            "{rows} hidden-state rows cannot cover {n} generated tokens (expected at least {})",
            n - 1
        ));
    }
    let take = |span: &TokenSpan| -> Result<Vec<f32>, String> {
        let j = span.last_piece;
        if j + 1 >= n {
            return Err(format!(
                "`{}` is the last generated token, and SGLang returns no state for the last \
                 token; let generation end with the end-of-sequence token after `{PLAN_TOKEN}` \
                 (no stop string there, max_new_tokens large enough)",
                span.token
            ));
        }
        let r = rows - (n - 1) + j;
        hidden.row(r).map(<[f32]>::to_vec).ok_or_else(|| {
            format!(
                "the state of `{}` (row {r}) lies inside a multi-row block that is not kept",
                span.token
            )
        })
    };
    let lon = take(&spans[0])?;
    let lat = take(&spans[1])?;
    let plan = take(&spans[2])?;
    if lon.is_empty() || lon.len() != lat.len() || lon.len() != plan.len() {
        return Err(format!(
            "decision-token states have widths {}, {}, {}; expected one non-zero width",
            lon.len(),
            lat.len(),
            plan.len()
        ));
    }
    let [lon_span, lat_span, plan_span] = spans;
    Ok(DecisionStates {
        tokens: [lon_span.token, lat_span.token, plan_span.token],
        lon,
        lat,
        plan,
    })
}

/// `meta_info.hidden_states`, with multi-row blocks reduced to their row count and last row.
#[derive(Debug, Default)]
struct HiddenBlocks(Vec<Block>);

#[derive(Debug)]
enum Block {
    /// A 1-D block: one row.
    Row(Vec<f32>),
    /// A 2-D block of `count` rows; only the last is kept.
    Rows { count: usize, last: Vec<f32> },
}

impl HiddenBlocks {
    fn row_count(&self) -> usize {
        self.0
            .iter()
            .map(|b| match b {
                Block::Row(_) => 1,
                Block::Rows { count, .. } => *count,
            })
            .sum()
    }

    fn row(&self, r: usize) -> Option<&[f32]> {
        let mut start = 0;
        for b in &self.0 {
            match b {
                Block::Row(v) if start == r => return Some(v),
                Block::Row(_) => start += 1,
                Block::Rows { count, last } => {
                    if r < start + count {
                        return (r == start + count - 1).then_some(last.as_slice());
                    }
                    start += count;
                }
            }
        }
        None
    }
}

impl<'de> Deserialize<'de> for HiddenBlocks {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Blocks;
        impl<'de> Visitor<'de> for Blocks {
            type Value = HiddenBlocks;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a list of hidden-state blocks")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<HiddenBlocks, A::Error> {
                let mut blocks = Vec::new();
                while let Some(b) = seq.next_element::<Block>()? {
                    blocks.push(b);
                }
                Ok(HiddenBlocks(blocks))
            }
        }
        d.deserialize_seq(Blocks)
    }
}

/// One entry of a block: a number (1-D block) or a row (2-D block).
enum Entry {
    Num(f32),
    Row(Vec<f32>),
}

impl<'de> Deserialize<'de> for Entry {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Entry;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number or a list of numbers")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Entry, E> {
                Ok(Entry::Num(v as f32))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Entry, E> {
                Ok(Entry::Num(v as f32))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Entry, E> {
                Ok(Entry::Num(v as f32))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Entry, A::Error> {
                let mut row = Vec::with_capacity(seq.size_hint().unwrap_or(0));
                while let Some(x) = seq.next_element::<f32>()? {
                    row.push(x);
                }
                Ok(Entry::Row(row))
            }
        }
        d.deserialize_any(V)
    }
}

impl<'de> Deserialize<'de> for Block {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Block;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a hidden-state row or a list of rows")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Block, A::Error> {
                let mut nums = Vec::new();
                let mut count = 0usize;
                let mut last = Vec::new();
                while let Some(entry) = seq.next_element::<Entry>()? {
                    match entry {
                        Entry::Num(x) if count == 0 => nums.push(x),
                        Entry::Row(r) if nums.is_empty() => {
                            count += 1;
                            last = r;
                        }
                        _ => {
                            return Err(de::Error::custom(
                                "a hidden-state block mixes numbers and rows",
                            ))
                        }
                    }
                }
                Ok(if count == 0 {
                    Block::Row(nums)
                } else {
                    Block::Rows { count, last }
                })
            }
        }
        d.deserialize_seq(V)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pieces(p: &[&str]) -> Vec<String> {
        p.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn the_last_decision_line_is_located_by_last_sub_word() {
        let p = pieces(&[
            "<lon:keep> <lat:keep_lane> <plan>\n", // an earlier, quoted decision line
            "DECISION:\nGo.\n",
            "<lon:",
            "stop>",
            "<lat:nudge_left>",
            " <pl",
            "an>",
            "<eos>",
        ]);
        let spans = locate_decision_tokens(&p).unwrap();
        let got: Vec<(&str, usize)> = spans
            .iter()
            .map(|s| (s.token.as_str(), s.last_piece))
            .collect();
        assert_eq!(
            got,
            [("<lon:stop>", 3), ("<lat:nudge_left>", 4), ("<plan>", 6)]
        );
    }

    #[test]
    fn decision_tokens_must_be_adjacent() {
        let p = pieces(&["<lon:keep> because <lat:keep_lane> <plan>", "<eos>"]);
        let err = locate_decision_tokens(&p).unwrap_err();
        assert_eq!(
            err,
            "the decision tokens are not adjacent (found `because` between them)"
        );
    }

    #[test]
    fn rows_are_counted_from_the_end_across_blocks() {
        // Two prefill chunks (3 + 2 rows), then decode rows 5 and 6.
        let json = "[[[0],[1],[2]], [[3],[4]], [5], [6]]";
        let blocks: HiddenBlocks = serde_json::from_str(json).unwrap();
        assert_eq!(blocks.row_count(), 7);
        assert_eq!(blocks.row(5), Some(&[5.0][..]));
        assert_eq!(
            blocks.row(4),
            Some(&[4.0][..]),
            "a block's last row is kept"
        );
        assert_eq!(blocks.row(3), None, "other prefill rows are dropped");
        assert_eq!(blocks.row(7), None);
        let mixed = serde_json::from_str::<HiddenBlocks>("[[1, [2]]]").unwrap_err();
        assert!(
            mixed.to_string().contains("mixes numbers and rows"),
            "{mixed}"
        );
    }
}
