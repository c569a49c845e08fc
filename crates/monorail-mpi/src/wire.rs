//! The messages between rank 0 and the workers, as bytes: a kind byte, then little-endian
//! integers, IEEE-754 bit patterns for values (bit-exact) and length-prefixed UTF-8 text.

use crate::TransportError;

/// One row's answer: its outputs, or the model's error as text.
pub(crate) type Row = Result<Vec<f64>, String>;

/// Everything rank 0 and the workers say to each other.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Message {
    /// Rank 0 → worker: the configuration every rank builds its model from.
    Config(Vec<u8>),
    /// Worker → rank 0: the model is built, batches may come.
    Ready,
    /// Worker → rank 0: the model could not be built (why).
    Failed(String),
    /// Rank 0 → worker: evaluate these rows, the first being evaluation `first`.
    Batch { batch: u64, first: u64, n_inputs: u64, inputs: Vec<f64> },
    /// Worker → rank 0: one answer per row of batch `batch`, in order.
    Results { batch: u64, rows: Vec<Row> },
    /// Worker → rank 0: evaluation `evaluation` of batch `batch` panicked (the message).
    Panicked { batch: u64, evaluation: u64, message: String },
    /// Rank 0 → worker: no more batches; return.
    Stop,
}

const CONFIG: u8 = 1;
const READY: u8 = 2;
const FAILED: u8 = 3;
const BATCH: u8 = 4;
const RESULTS: u8 = 5;
const PANICKED: u8 = 6;
const STOP: u8 = 7;

fn put_u64(out: &mut Vec<u8>, value: u64) {
    out.extend_from_slice(&value.to_le_bytes());
}

fn put_text(out: &mut Vec<u8>, text: &str) {
    put_u64(out, text.len() as u64);
    out.extend_from_slice(text.as_bytes());
}

fn put_values(out: &mut Vec<u8>, values: &[f64]) {
    put_u64(out, values.len() as u64);
    for v in values {
        out.extend_from_slice(&v.to_bits().to_le_bytes());
    }
}

impl Message {
    /// The message as bytes.
    pub(crate) fn encode(&self) -> Vec<u8> {
        let mut out = Vec::new();
        match self {
            Message::Config(bytes) => {
                out.push(CONFIG);
                put_u64(&mut out, bytes.len() as u64);
                out.extend_from_slice(bytes);
            }
            Message::Ready => out.push(READY),
            Message::Failed(message) => {
                out.push(FAILED);
                put_text(&mut out, message);
            }
            Message::Batch { batch, first, n_inputs, inputs } => {
                out.push(BATCH);
                put_u64(&mut out, *batch);
                put_u64(&mut out, *first);
                put_u64(&mut out, *n_inputs);
                put_values(&mut out, inputs);
            }
            Message::Results { batch, rows } => {
                out.push(RESULTS);
                put_u64(&mut out, *batch);
                put_u64(&mut out, rows.len() as u64);
                for row in rows {
                    match row {
                        Ok(values) => {
                            out.push(0);
                            put_values(&mut out, values);
                        }
                        Err(message) => {
                            out.push(1);
                            put_text(&mut out, message);
                        }
                    }
                }
            }
            Message::Panicked { batch, evaluation, message } => {
                out.push(PANICKED);
                put_u64(&mut out, *batch);
                put_u64(&mut out, *evaluation);
                put_text(&mut out, message);
            }
            Message::Stop => out.push(STOP),
        }
        out
    }

    /// The message in `bytes`, received from rank `from`.
    pub(crate) fn decode(bytes: &[u8], from: usize) -> Result<Message, TransportError> {
        let mut reader = Reader { bytes, at: 0, from };
        let message = match reader.byte()? {
            CONFIG => {
                let n = reader.len()?;
                Message::Config(reader.take(n)?.to_vec())
            }
            READY => Message::Ready,
            FAILED => Message::Failed(reader.text()?),
            BATCH => Message::Batch {
                batch: reader.u64()?,
                first: reader.u64()?,
                n_inputs: reader.u64()?,
                inputs: reader.values()?,
            },
            RESULTS => {
                let batch = reader.u64()?;
                let n_rows = reader.len()?;
                let mut rows = Vec::with_capacity(n_rows.min(bytes.len()));
                for _ in 0..n_rows {
                    rows.push(match reader.byte()? {
                        0 => Ok(reader.values()?),
                        1 => Err(reader.text()?),
                        other => return Err(reader.malformed(&format!("row status {other}"))),
                    });
                }
                Message::Results { batch, rows }
            }
            PANICKED => Message::Panicked {
                batch: reader.u64()?,
                evaluation: reader.u64()?,
                message: reader.text()?,
            },
            STOP => Message::Stop,
            other => return Err(reader.malformed(&format!("message kind {other}"))),
        };
        if reader.at != bytes.len() {
            return Err(reader.malformed("trailing bytes"));
        }
        Ok(message)
    }
}

/// Reads a message's fields in order.
struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
    from: usize,
}

impl Reader<'_> {
    fn malformed(&self, what: &str) -> TransportError {
        TransportError {
            rank: self.from,
            message: format!("malformed message ({what} at byte {})", self.at),
        }
    }

    fn take(&mut self, n: usize) -> Result<&[u8], TransportError> {
        let end = self.at.checked_add(n).filter(|&end| end <= self.bytes.len());
        let Some(end) = end else {
            return Err(self.malformed("truncated"));
        };
        let out = &self.bytes[self.at..end];
        self.at = end;
        Ok(out)
    }

    fn byte(&mut self) -> Result<u8, TransportError> {
        Ok(self.take(1)?[0])
    }

    fn u64(&mut self) -> Result<u64, TransportError> {
        let mut word = [0; 8];
        word.copy_from_slice(self.take(8)?);
        Ok(u64::from_le_bytes(word))
    }

    fn len(&mut self) -> Result<usize, TransportError> {
        let n = self.u64()?;
        usize::try_from(n).map_err(|_| self.malformed("length"))
    }

    fn text(&mut self) -> Result<String, TransportError> {
        let n = self.len()?;
        let bytes = self.take(n)?.to_vec();
        String::from_utf8(bytes).map_err(|_| self.malformed("text is not UTF-8"))
    }

    fn values(&mut self) -> Result<Vec<f64>, TransportError> {
        let n = self.len()?;
        let raw = self.take(n.checked_mul(8).ok_or_else(|| self.malformed("length"))?)?;
        Ok(raw
            .chunks_exact(8)
            .map(|word| {
                let mut bits = [0; 8];
                bits.copy_from_slice(word);
                f64::from_bits(u64::from_le_bytes(bits))
            })
            .collect())
    }
}
