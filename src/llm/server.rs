//! A loopback HTTP server that speaks the chat-completions API from a script: recorded
//! responses (`castl translate --replay DIR`) or chosen faults (tests: 429 with `Retry-After`,
//! 500, a dropped connection, a truncated body, a stalled server, prose). It binds 127.0.0.1
//! only.

use crate::pipeline::display_path;
use serde_json::{Value, json};
use std::io::{BufRead, BufReader, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

/// One scripted answer.
#[derive(Debug, Clone, PartialEq)]
pub enum Scripted {
    /// A status, a body and extra headers.
    Reply {
        status: u16,
        body: String,
        headers: Vec<(String, String)>,
    },
    /// Close the connection without an answer.
    Drop,
    /// A 200 whose body is cut short.
    Truncated(String),
    /// Say nothing for this long, then close (a server slower than the client's timeout).
    Stall(std::time::Duration),
}

impl Scripted {
    /// A chat completion whose message is `content`.
    pub fn chat(content: &str) -> Scripted {
        Scripted::ok(completion(content, 100, 20))
    }
    /// A 200 with this JSON body.
    pub fn ok(body: Value) -> Scripted {
        Scripted::Reply {
            status: 200,
            body: body.to_string(),
            headers: Vec::new(),
        }
    }
    pub fn status(status: u16, retry_after: Option<&str>) -> Scripted {
        Scripted::Reply {
            status,
            body: json!({"error": {"message": format!("scripted {status}")}}).to_string(),
            headers: retry_after
                .map(|r| vec![("Retry-After".to_string(), r.to_string())])
                .unwrap_or_default(),
        }
    }
}

/// A chat-completion body.
pub fn completion(content: &str, prompt: u64, completion_tokens: u64) -> Value {
    json!({
        "id": "castl-scripted",
        "object": "chat.completion",
        "choices": [{"index": 0, "message": {"role": "assistant", "content": content}, "finish_reason": "stop"}],
        "usage": {"prompt_tokens": prompt, "completion_tokens": completion_tokens, "total_tokens": prompt + completion_tokens},
    })
}

/// A request the server received.
#[derive(Debug, Clone, PartialEq)]
pub struct Received {
    pub path: String,
    pub headers: Vec<(String, String)>,
    pub body: String,
}

/// Why a recording cannot be replayed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReplayError {
    #[error("{0} is not a recorded response: {1}")]
    NotResponse(String, String),
    #[error("no transcript at {0}: it holds no recorded responses (001-response.json, ...)")]
    Empty(String),
    #[error("cannot start the loopback replay server: {0}")]
    Start(String),
}

/// The files `--record` writes for a conversation, in order: `NNN-request.json` and
/// `NNN-response.json` for each call, pretty-printed (the key is never in them: it travels in
/// a header the recorder does not see).
pub fn recording(log: &[(Value, Value)]) -> Vec<(String, String)> {
    let pretty = |v: &Value| format!("{}\n", serde_json::to_string_pretty(v).unwrap_or_default());
    log.iter()
        .enumerate()
        .flat_map(|(i, (q, r))| {
            [
                (format!("{:03}-request.json", i + 1), pretty(q)),
                (format!("{:03}-response.json", i + 1), pretty(r)),
            ]
        })
        .collect()
}

/// The running server; it stops when dropped.
#[derive(Debug)]
pub struct Server {
    pub url: String,
    pub received: Arc<Mutex<Vec<Received>>>,
    stop: Arc<AtomicBool>,
    addr: std::net::SocketAddr,
    thread: Option<std::thread::JoinHandle<()>>,
}

fn read_request(s: &mut TcpStream) -> std::io::Result<Received> {
    let mut r = BufReader::new(s.try_clone()?);
    let mut line = String::new();
    r.read_line(&mut line)?;
    let path = line.split_whitespace().nth(1).unwrap_or("").to_string();
    let mut headers = Vec::new();
    let mut len = 0usize;
    loop {
        let mut h = String::new();
        if r.read_line(&mut h)? == 0 || h == "\r\n" || h == "\n" {
            break;
        }
        if let Some((k, v)) = h.trim_end().split_once(':') {
            let (k, v) = (k.trim().to_string(), v.trim().to_string());
            if k.eq_ignore_ascii_case("content-length") {
                len = v.parse().unwrap_or(0).min(16 << 20);
            }
            headers.push((k, v));
        }
    }
    let mut body = vec![0; len];
    r.read_exact(&mut body)?;
    Ok(Received {
        path,
        headers,
        body: String::from_utf8_lossy(&body).into_owned(),
    })
}

impl Server {
    pub fn start(script: Vec<Scripted>) -> std::io::Result<Server> {
        let listener = TcpListener::bind("127.0.0.1:0")?;
        let addr = listener.local_addr()?;
        let received = Arc::new(Mutex::new(Vec::new()));
        let stop = Arc::new(AtomicBool::new(false));
        let (rx, st) = (received.clone(), stop.clone());
        let thread = std::thread::spawn(move || {
            let mut script = script.into_iter();
            for conn in listener.incoming() {
                if st.load(Ordering::SeqCst) {
                    break;
                }
                let Ok(mut s) = conn else { continue };
                let Ok(req) = read_request(&mut s) else {
                    continue;
                };
                if let Ok(mut v) = rx.lock() {
                    v.push(req);
                }
                let answer = script.next().unwrap_or(Scripted::Reply {
                    status: 500,
                    body: json!({"error": {"message": "the script has no more answers"}})
                        .to_string(),
                    headers: Vec::new(),
                });
                let (status, body, headers, cut) = match answer {
                    Scripted::Drop => continue,
                    Scripted::Stall(d) => {
                        std::thread::sleep(d);
                        continue;
                    }
                    Scripted::Reply {
                        status,
                        body,
                        headers,
                    } => (status, body, headers, None),
                    Scripted::Truncated(b) => {
                        let n = b.len();
                        (200, b, Vec::new(), Some(n / 2))
                    }
                };
                let mut head = format!(
                    "HTTP/1.1 {status} Scripted\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n",
                    cut.map_or(body.len(), |c| c)
                );
                for (k, v) in headers {
                    head.push_str(&format!("{k}: {v}\r\n"));
                }
                head.push_str("\r\n");
                let bytes = &body.as_bytes()[..cut.unwrap_or(body.len()).min(body.len())];
                let _ = s
                    .write_all(head.as_bytes())
                    .and_then(|()| s.write_all(bytes));
            }
        });
        Ok(Server {
            url: format!("http://{addr}/v1"),
            received,
            stop,
            addr,
            thread: Some(thread),
        })
    }

    /// A server answering with the responses recorded in `dir` (`001-response.json`, ...),
    /// in order.
    pub fn replay(dir: &std::path::Path) -> Result<Server, ReplayError> {
        let mut answers = Vec::new();
        for i in 1.. {
            let f = dir.join(format!("{i:03}-response.json"));
            let Ok(t) = std::fs::read_to_string(&f) else {
                break;
            };
            match serde_json::from_str::<Value>(&t) {
                Ok(v) => answers.push(Scripted::ok(v)),
                Err(e) => return Err(ReplayError::NotResponse(display_path(&f), e.to_string())),
            }
        }
        if answers.is_empty() {
            return Err(ReplayError::Empty(display_path(dir)));
        }
        Server::start(answers).map_err(|e| ReplayError::Start(e.to_string()))
    }

    /// The requests so far.
    pub fn requests(&self) -> Vec<Received> {
        self.received.lock().map(|v| v.clone()).unwrap_or_default()
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        let _ = TcpStream::connect(self.addr);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}
