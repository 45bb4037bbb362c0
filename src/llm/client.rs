//! An OpenAI-compatible chat client (`POST {base}/chat/completions`): OpenAI, Ollama, vLLM and
//! llama.cpp servers all speak it. Blocking, with a timeout per request and bounded retries
//! with exponential backoff on 429 (honouring `Retry-After`), 5xx and dropped connections.
//! Token usage and latency are kept per call. The API key is sent in the `Authorization`
//! header and nowhere else: it is never printed, logged or recorded.

use serde_json::{Value, json};
use std::time::{Duration, Instant};

/// An API key: its `Debug` and `Display` never show it.
#[derive(Clone, PartialEq, Eq)]
pub struct ApiKey(String);

impl ApiKey {
    pub fn new(k: impl Into<String>) -> Self {
        ApiKey(k.into())
    }
}

impl std::fmt::Debug for ApiKey {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("ApiKey(***)")
    }
}

/// Where and how to talk to the server.
#[derive(Debug, Clone)]
pub struct Config {
    /// `https://api.openai.com/v1`, `http://localhost:11434/v1` (Ollama), ...
    pub base_url: String,
    pub model: String,
    pub key: Option<ApiKey>,
    pub timeout: Duration,
    /// Retries after the first attempt.
    pub retries: usize,
    /// The first backoff; it doubles each retry (a `Retry-After` header overrides it).
    pub backoff: Duration,
    pub temperature: Option<f64>,
    pub seed: Option<u64>,
}

impl Config {
    /// From `CASTL_LLM_BASE_URL`, `CASTL_LLM_MODEL` and `OPENAI_API_KEY` (flags override).
    pub fn from_env() -> Config {
        let var = |k: &str| std::env::var(k).ok().filter(|v| !v.is_empty());
        Config {
            base_url: var("CASTL_LLM_BASE_URL")
                .unwrap_or_else(|| "https://api.openai.com/v1".into()),
            model: var("CASTL_LLM_MODEL").unwrap_or_else(|| "gpt-4o".into()),
            key: var("OPENAI_API_KEY").map(ApiKey),
            timeout: Duration::from_secs(120),
            retries: 4,
            backoff: Duration::from_millis(500),
            temperature: Some(0.0),
            seed: Some(0),
        }
    }
}

/// One message of a conversation.
#[derive(Debug, Clone, PartialEq)]
pub struct Message {
    pub role: &'static str,
    pub content: String,
}

impl Message {
    pub fn system(s: impl Into<String>) -> Self {
        Message {
            role: "system",
            content: s.into(),
        }
    }
    pub fn user(s: impl Into<String>) -> Self {
        Message {
            role: "user",
            content: s.into(),
        }
    }
    pub fn assistant(s: impl Into<String>) -> Self {
        Message {
            role: "assistant",
            content: s.into(),
        }
    }
}

/// What one call cost.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Usage {
    pub prompt_tokens: u64,
    pub completion_tokens: u64,
    pub latency: Duration,
    /// HTTP attempts it took (1 without retries).
    pub attempts: usize,
}

impl std::ops::AddAssign for Usage {
    fn add_assign(&mut self, o: Usage) {
        self.prompt_tokens += o.prompt_tokens;
        self.completion_tokens += o.completion_tokens;
        self.latency += o.latency;
        self.attempts += o.attempts;
    }
}

/// A reply: the text and what it cost.
#[derive(Debug, Clone, PartialEq)]
pub struct Reply {
    pub content: String,
    pub usage: Usage,
}

/// Why no reply came.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LlmError {
    #[error("cannot reach the LLM server at {url}: {why}")]
    Unreachable { url: String, why: String },
    #[error("the LLM server answered {status} after {attempts} attempt(s): {body}")]
    Status {
        status: u16,
        body: String,
        attempts: usize,
    },
    #[error("the LLM server's answer is not a chat completion: {0}")]
    BadResponse(String),
    #[error("no API key: set OPENAI_API_KEY (or give a local server with CASTL_LLM_BASE_URL)")]
    NoKey,
}

/// Called with each request and response body (for `--record`); never sees the key.
pub type Recorder<'a> = &'a mut dyn FnMut(&Value, &Value);

#[derive(Debug)]
pub struct Client {
    pub config: Config,
    http: reqwest::blocking::Client,
}

/// The longest reply castl reads (a spec is a few kilobytes).
pub const MAX_REPLY: usize = 256 * 1024;

impl Client {
    pub fn new(config: Config) -> Result<Client, LlmError> {
        let remote =
            !(config.base_url.contains("://localhost") || config.base_url.contains("://127.0.0.1"));
        if config.key.is_none() && remote && config.base_url.contains("api.openai.com") {
            return Err(LlmError::NoKey);
        }
        let http = reqwest::blocking::Client::builder()
            .timeout(config.timeout)
            .build()
            .map_err(|e| LlmError::Unreachable {
                url: config.base_url.clone(),
                why: e.to_string(),
            })?;
        Ok(Client { config, http })
    }

    /// The request body for a conversation (what `--record` saves).
    pub fn body(&self, messages: &[Message], schema: Option<&Value>) -> Value {
        let mut b = json!({
            "model": self.config.model,
            "messages": messages.iter().map(|m| json!({"role": m.role, "content": m.content})).collect::<Vec<_>>(),
        });
        if let Some(t) = self.config.temperature {
            b["temperature"] = json!(t);
        }
        if let Some(s) = self.config.seed {
            b["seed"] = json!(s);
        }
        if let Some(s) = schema {
            b["response_format"] = json!({"type": "json_schema", "json_schema": {"name": "castl_spec", "schema": s, "strict": true}});
        }
        b
    }

    /// One chat completion, retried as the module says.
    pub fn chat(
        &self,
        messages: &[Message],
        schema: Option<&Value>,
        record: Option<Recorder>,
    ) -> Result<Reply, LlmError> {
        let url = format!(
            "{}/chat/completions",
            self.config.base_url.trim_end_matches('/')
        );
        let body = self.body(messages, schema);
        let start = Instant::now();
        let mut wait = self.config.backoff;
        let mut last: Option<LlmError> = None;
        let mut record = record;
        for attempt in 1..=self.config.retries + 1 {
            if attempt > 1 {
                std::thread::sleep(wait);
                wait = wait.saturating_mul(2).min(Duration::from_secs(30));
            }
            let mut req = self.http.post(&url).json(&body);
            if let Some(k) = &self.config.key {
                req = req.bearer_auth(&k.0);
            }
            let resp = match req.send() {
                Ok(r) => r,
                Err(e) => {
                    last = Some(LlmError::Unreachable {
                        url: url.clone(),
                        why: why(&e, self.config.timeout),
                    });
                    continue;
                }
            };
            let status = resp.status().as_u16();
            let retry_after = resp
                .headers()
                .get("retry-after")
                .and_then(|v| v.to_str().ok())
                .and_then(|v| v.trim().parse::<f64>().ok())
                .filter(|s| s.is_finite() && *s >= 0.0)
                .map(|s| Duration::from_secs_f64(s.min(60.0)));
            let text = match resp.text() {
                Ok(t) => t,
                Err(e) => {
                    last = Some(LlmError::Unreachable {
                        url: url.clone(),
                        why: why(&e, self.config.timeout),
                    });
                    continue;
                }
            };
            if status == 429 || status >= 500 {
                if let Some(ra) = retry_after {
                    wait = ra;
                }
                last = Some(LlmError::Status {
                    status,
                    body: short(&text),
                    attempts: attempt,
                });
                continue;
            }
            if status >= 400 {
                return Err(LlmError::Status {
                    status,
                    body: short(&text),
                    attempts: attempt,
                });
            }
            if text.len() > MAX_REPLY {
                return Err(LlmError::BadResponse(format!(
                    "{} bytes, more than castl reads ({MAX_REPLY})",
                    text.len()
                )));
            }
            let v: Value = match serde_json::from_str(&text) {
                Ok(v) => v,
                Err(e) => {
                    // A truncated body is a transport fault: try again.
                    last = Some(LlmError::BadResponse(format!("not JSON ({e})")));
                    continue;
                }
            };
            if let Some(r) = record.as_mut() {
                r(&body, &v);
            }
            let content = v["choices"][0]["message"]["content"]
                .as_str()
                .ok_or_else(|| LlmError::BadResponse("no `choices[0].message.content`".into()))?
                .to_string();
            let usage = Usage {
                prompt_tokens: v["usage"]["prompt_tokens"].as_u64().unwrap_or(0),
                completion_tokens: v["usage"]["completion_tokens"].as_u64().unwrap_or(0),
                latency: start.elapsed(),
                attempts: attempt,
            };
            return Ok(Reply { content, usage });
        }
        Err(last.unwrap_or_else(|| LlmError::Unreachable {
            url,
            why: "no attempt made".into(),
        }))
    }
}

/// What went wrong with a request, in one line: a timeout says so, other errors give their
/// causes (reqwest's own text is only "error sending request").
fn why(e: &reqwest::Error, timeout: Duration) -> String {
    if e.is_timeout() {
        return format!(
            "no answer within {:.1} s (timed out)",
            timeout.as_secs_f64()
        );
    }
    let mut s = e.to_string();
    let mut src = std::error::Error::source(e);
    while let Some(c) = src {
        s.push_str(": ");
        s.push_str(&c.to_string());
        src = c.source();
    }
    short(&s)
}

/// An error text cut to one readable line.
fn short(s: &str) -> String {
    let one: String = s.split_whitespace().collect::<Vec<_>>().join(" ");
    if one.chars().count() > 300 {
        format!("{}…", one.chars().take(300).collect::<String>())
    } else {
        one
    }
}
